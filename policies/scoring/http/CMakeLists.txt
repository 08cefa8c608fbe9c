# wiser_scoring_http: the HTTP scoring backends of the GWM-MPC planner
# (`embeddings`: an OpenAI-compatible /v1/embeddings server such as vLLM with
# Qwen3-VL-Embedding; `gwm-server`: the paper's scoring service), their
# Boost.Beast HTTP/1.1 client and PNG/base64 encoding. The scorer interface
# comes from wiser_scoring; Boost and OpenCV stay private.
add_library(wiser_scoring_http
  http_client.cc
  png_base64.cc
  embeddings_backend.cc
  gwm_server_backend.cc
)
target_link_libraries(wiser_scoring_http
  PUBLIC wiser_scoring wiser_policies wiser_scenes nlohmann_json::nlohmann_json
  PRIVATE wiser_common Boost::boost Threads::Threads opencv::core opencv::imgcodecs
          opencv::imgproc)
wiser_headers(wiser_scoring_http HEADERS http_answer_reader.h)
