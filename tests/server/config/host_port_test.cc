// host:port form and the loopback test behind "safe by default".
#include "server/config/host_port.h"

#include <gtest/gtest.h>

#include <string>

namespace rotsync::config {
namespace {

TEST(HostPort, Form) {
  for (const char* ok : {"127.0.0.1:50051", "0.0.0.0:0", "[::1]:50051", "localhost:1",
                         "example.com:65535"}) {
    EXPECT_EQ(host_port_problem(ok, "--listen", false), "") << ok;
  }
  for (const char* bad : {"", "127.0.0.1", ":50051", "127.0.0.1:70000", "::1:50051",
                          "host:port", "127.0.0.1:-1", "[::1:50051"}) {
    const std::string m = host_port_problem(bad, "--listen", false);
    EXPECT_EQ(m.rfind("--listen ", 0), 0u) << bad << ": " << m;
  }
  EXPECT_EQ(host_port_problem("", "--metrics-listen", true), "");
  EXPECT_EQ(host_port_problem("x", "--metrics-listen", true),
            "--metrics-listen is 'x'; expected host:port, e.g. 127.0.0.1:50051");
}

TEST(HostPort, Loopback) {
  for (const char* loopback :
       {"127.0.0.1:50051", "127.5.6.7:1", "127.255.255.255:0", "[::1]:50051", "localhost:1",
        "LOCALHOST:50051", "LocalHost:1", "127.0.0.1", "[::1]", "::1", "localhost",
        "[0:0:0:0:0:0:0:1]:1"}) {
    EXPECT_TRUE(is_loopback_host(loopback)) << loopback;
  }
  for (const char* beyond :
       {"0.0.0.0:50051", "[::]:50051", "10.0.0.1:50051", "192.168.1.2:1", "128.0.0.1:1",
        "example.com:50051", "127.0.0.1.example.com:1", "localhost.example.com:1",
        "localhost.:1", "[::ffff:127.0.0.1]:50051", "[::1%lo]:1", "127.1:1", "0177.0.0.1:1",
        "127.0.0.01:1", "[::1]x:1", "", ":50051", "0.0.0.0", "[::]", "::", "[::2]:1"}) {
    EXPECT_FALSE(is_loopback_host(beyond)) << beyond;
  }
  // inet_pton reads C strings: a NUL must not cut the host short.
  EXPECT_FALSE(is_loopback_host(std::string("127.0.0.1\0.example.com:1", 25)));
  EXPECT_FALSE(is_loopback_host(std::string("localhost\0:1", 12)));
}

}  // namespace
}  // namespace rotsync::config
