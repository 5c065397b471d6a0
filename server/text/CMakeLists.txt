# rotsync::text: strict UTF-8 and control characters, for the codec's ids
# and the auth library's claims. No dependencies.
add_library(rotsync_text utf8.cc)
add_library(rotsync::text ALIAS rotsync_text)
target_include_directories(rotsync_text PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_compile_features(rotsync_text PUBLIC cxx_std_20)
rotsync_warnings(rotsync_text)
