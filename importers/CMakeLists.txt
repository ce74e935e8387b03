# Offline importers and exporters: BVH (ours) and glTF (tinygltf).
add_library(mocapdb_importers
  src/bvh_digits.cc
  src/bvh_reader.cc
  src/bvh_format_record.cc
  src/bvh_number.cc
  src/bvh_writer.cc
  src/file_io.cc
  src/gltf_meshopt.cc
  src/gltf_reader.cc
  src/gltf_skeleton.cc
  src/gltf_writer.cc
  src/import.cc
  src/labels.cc
)
add_library(mocapdb::importers ALIAS mocapdb_importers)
target_include_directories(mocapdb_importers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mocapdb_importers
  PUBLIC mocapdb::runtime
  PRIVATE TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json meshoptimizer::meshoptimizer
          mocapdb_warnings)
