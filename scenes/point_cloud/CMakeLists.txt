# wiser_point_cloud: world-frame point clouds back-projected from depth images.
# PCL (CropBox, VoxelGrid) is private: the public header is PCL-free.
add_library(wiser_point_cloud point_cloud.cc)
target_link_libraries(wiser_point_cloud
  PUBLIC wiser_scenes Eigen3::Eigen
  PRIVATE pcl::filters pcl::common)
wiser_headers(wiser_point_cloud)
