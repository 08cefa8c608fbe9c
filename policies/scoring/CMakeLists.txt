# wiser_scoring: the scorer interface of the GWM-MPC planner
# (scoring_backend.h, header-only) and the backends that need no server
# (offline_backends.h: `oracle`, `uniform`). The backends with heavy
# dependencies are libraries of their own, so that those dependencies stay
# inside them: http/ (wiser_scoring_http: Boost.Beast, OpenCV) and mini/
# (wiser_scoring_mini: LibTorch).
add_library(wiser_scoring offline_backends.cc)
target_link_libraries(wiser_scoring PUBLIC wiser_policies wiser_scenes nlohmann_json::nlohmann_json)
wiser_headers(wiser_scoring HEADERS scoring_backend.h)
add_subdirectory(http)
add_subdirectory(mini)
