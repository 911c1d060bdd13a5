# The daemons' logic: the core plus messages, still no clock and no socket.
add_library(tturt_node ${_tturt_library_type}
  signing.cpp
  config.cpp
  digest.cpp
  translators.cpp
  loop_stats.cpp
  controller_node.cpp
  sim_node.cpp)
target_link_libraries(tturt_node PUBLIC tturt_core tturt_params tturt_msgs)
target_include_directories(tturt_node PRIVATE ${PROJECT_SOURCE_DIR}/cpp/src)
set_target_properties(tturt_node PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(tturt_node PRIVATE -Wall -Wextra -Wpedantic)
# Signed messages (node/signing.hpp) use OpenSSL's libcrypto (Debian: libssl-dev) where
# it is found; without it the daemons build and run unsigned and refuse a key file.
option(TTURT_SIGNING "sign messages with OpenSSL's libcrypto when it is found" ON)
if(TTURT_SIGNING)
  find_package(OpenSSL 3.0 COMPONENTS Crypto)
endif()
if(TTURT_SIGNING AND OPENSSL_CRYPTO_LIBRARY)
  target_link_libraries(tturt_node PRIVATE OpenSSL::Crypto)
  target_compile_definitions(tturt_node PRIVATE TTURT_HAVE_OPENSSL=1)
  message(STATUS "tturt: message signing with ${OPENSSL_CRYPTO_LIBRARY} (OpenSSL ${OPENSSL_VERSION})")
  set(TTURT_HAVE_SIGNING ON PARENT_SCOPE)
else()
  target_compile_definitions(tturt_node PRIVATE TTURT_HAVE_OPENSSL=0)
  message(WARNING "tturt: building WITHOUT message signing: OpenSSL's libcrypto >= 3.0 was not found "
                  "(or TTURT_SIGNING is OFF). Debian: apt install libssl-dev, then rebuild.")
  set(TTURT_HAVE_SIGNING OFF PARENT_SCOPE)
endif()
