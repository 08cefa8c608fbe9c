# wiser_policies: the policy interface, socket transports and built-in
# policies. Depends on wiser_tasks. (Filled in by the policy issues.)
add_library(wiser_policies INTERFACE)
target_link_libraries(wiser_policies INTERFACE wiser_tasks)
