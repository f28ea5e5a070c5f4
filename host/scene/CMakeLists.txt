add_library(fracvol_scene STATIC scene_json.cpp scene_reader.cpp scene_writer.cpp scene_overrides.cpp
            json_reader.cpp json_messages.cpp json_syntax.cpp scene_defaults.cpp)
target_include_directories(fracvol_scene PUBLIC ${PROJECT_SOURCE_DIR})
# PUBLIC: scene_json.h exposes nlohmann::json in its interface.
target_link_libraries(fracvol_scene PUBLIC nlohmann_json::nlohmann_json)
target_compile_options(fracvol_scene PRIVATE ${FRACVOL_WARNINGS})
