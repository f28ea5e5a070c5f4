# Multi-resolution volumes (docs/lod.md): what is device-independent here, the render in host/render.
# The brick store on disk (the paper's central storage): no OpenCL.
add_library(fracvol_brick_store STATIC brick_store.cpp)
target_include_directories(fracvol_brick_store PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(fracvol_brick_store PUBLIC fracvol_common ZLIB::ZLIB)
target_compile_options(fracvol_brick_store PRIVATE ${FRACVOL_WARNINGS})

# Camera paths, zoom sequences and the files of a frame sequence: no OpenCL.
add_library(fracvol_sequence STATIC camera_path.cpp frame_files.cpp)
target_include_directories(fracvol_sequence PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(fracvol_sequence PUBLIC fracvol_common fracvol_scene nlohmann_json::nlohmann_json)
target_compile_options(fracvol_sequence PRIVATE ${FRACVOL_WARNINGS})

# The multi-resolution renderer: levels, per-frame windows, the brick cache, the tile passes.
add_library(fracvol_lod STATIC brick_cache.cpp empty_bricks.cpp file_levels.cpp fractal_lod_source.cpp host_brick_cache.cpp
            lod_frame.cpp
            lod_renderer.cpp)
target_include_directories(fracvol_lod PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(fracvol_lod PUBLIC fracvol_render fracvol_volume fracvol_brick_store fracvol_sequence)
target_compile_options(fracvol_lod PRIVATE ${FRACVOL_WARNINGS})
