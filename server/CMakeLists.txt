add_subdirectory(text)     # strict UTF-8 and control characters
add_subdirectory(config)   # settings, defaults, validation
add_subdirectory(auth)     # tokens: JWS verification, keys, the access policy
add_subdirectory(core)     # rooms, objects, ticks: no gRPC, no clock reads
add_subdirectory(limits)   # per-principal fair-share limits: no gRPC, no clock reads
add_subdirectory(runtime)  # rooms under locks, the tick thread
add_subdirectory(codec)    # proto <-> core, frame encoding
add_subdirectory(metrics)  # Prometheus metrics
add_subdirectory(grpc)     # the rotsync.v1 service (gRPC callback API)
add_subdirectory(rotsyncd) # flags, logging, main
