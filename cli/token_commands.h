// `rotsync token ...`: keys and bearer tokens for rotsyncd's --auth-keys
// (docs/SECURITY.md), made with rotsync::auth's signer (OpenSSL). No server
// is contacted.
//
//   keygen   --alg EdDSA|HS256 --kid KID --private FILE [--jwks FILE]
//            A new signing key: the private JWK goes to FILE (created, mode
//            0600; an existing file is never overwritten), and with --jwks
//            its public JWK (for HS256 the shared secret) is added to the
//            JWK Set file rotsyncd reads (created if missing; replaced by
//            rename, so that rotsyncd's reload sees a whole file; mode 0600
//            when it holds an HS256 secret, else 0644; a kid already in it
//            is an error and changes nothing).
//   mint     --key FILE [--kid KID] --sub S [--role backend|player|spectator]
//            [--room R]... [--all-rooms] [--own LABEL]... --ttl DURATION
//            [--iss ISS] [--aud AUD] [--not-before DURATION]
//            Prints a signed token (compact JWS) on one line. Durations are
//            whole numbers with a unit, s m h d, combinable: 90s, 30m, 1h30m.
//            The role defaults to spectator, the least privilege (as
//            rotsyncd reads a token without one).
//   inspect  [TOKEN | -]   (TOKEN defaults to $ROTSYNC_TOKEN; - reads stdin)
//            Prints the header and claims as JSON, WITHOUT verifying the
//            signature (the output says so), with iat, nbf and exp also as
//            UTC dates.
//
// Exit statuses (cli/run.h): 0 done; 2 bad input (a flag, a duration, a
// claim the signer refuses, a --key file that cannot be used, a TOKEN that
// is not a JWS), nothing written; 1 the work could not be done (a file to
// write exists, cannot be written, or the JWK Set already holds the kid or
// is not one), one line "rotsync token CMD: message" on stderr.
// Nothing here prints a private key, a secret or (except mint's output) a
// token.
#pragma once

#include <iosfwd>

#include <CLI/CLI.hpp>

namespace rotsync::cli {

// Adds `token` and its subcommands to app. Results go to `out`, failures and
// warnings to `err`; a failure's exit status is stored in `exit_status`
// (main() returns it when run() returns kExitOk). All three must outlive
// app.
void add_token_commands(CLI::App& app, std::ostream& out, std::ostream& err, int& exit_status);

}  // namespace rotsync::cli
