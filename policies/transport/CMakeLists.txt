# wiser_transport: the msgpack value codec, openpi's numpy array convention and
# WebSocket connections (Boost.Beast). Depends on no other wiser library; the
# codec files (msgpack_value, ndarray, value_json) contain no socket code. Boost
# and msgpack stay private: the public headers include neither.
add_library(wiser_transport
  msgpack_value.cc
  ndarray.cc
  value_json.cc
  websocket.cc
  websocket_server.cc
)
target_link_libraries(wiser_transport PUBLIC nlohmann_json::nlohmann_json
                      PRIVATE msgpackc-cxx Boost::boost Threads::Threads)
wiser_headers(wiser_transport HEADERS websocket_impl.h)
