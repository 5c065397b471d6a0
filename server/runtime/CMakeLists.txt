# rotsync::runtime — the server's rooms under locks, and the thread that
# ticks them on their deadlines. No gRPC: frames leave through the
# RoomPublisher interface the service implements.
find_package(Threads REQUIRED)
add_library(rotsync_runtime room_registry.cc tick_driver.cc)
add_library(rotsync::runtime ALIAS rotsync_runtime)
target_link_libraries(rotsync_runtime PUBLIC rotsync::core Threads::Threads)
rotsync_warnings(rotsync_runtime)
