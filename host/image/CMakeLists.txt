add_library(fracvol_image STATIC image_io.cpp)
target_include_directories(fracvol_image PUBLIC ${PROJECT_SOURCE_DIR})
# PUBLIC: tests inspect the files with the libraries' own readers.
target_link_libraries(fracvol_image PUBLIC fracvol_common OpenEXR::OpenEXR PNG::PNG)
target_compile_options(fracvol_image PRIVATE ${FRACVOL_WARNINGS})
