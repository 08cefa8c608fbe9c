# wiser_reports: reads result files and writes tables and the static site.
# Links no simulator. (Filled in by the reports issue.)
add_library(wiser_reports INTERFACE)
