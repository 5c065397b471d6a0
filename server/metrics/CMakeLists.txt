# rotsync::metrics — rotsyncd's Prometheus metrics (prometheus-cpp) and the
# HTTP endpoint that serves them. No gRPC: the service layer reports to it
# (status codes arrive as plain numbers).
find_package(prometheus-cpp CONFIG REQUIRED)
add_library(rotsync_metrics metrics.cc)
add_library(rotsync::metrics ALIAS rotsync_metrics)
target_include_directories(rotsync_metrics PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(rotsync_metrics PUBLIC
  rotsync::runtime prometheus-cpp::core prometheus-cpp::pull absl::status absl::statusor)
rotsync_warnings(rotsync_metrics)
