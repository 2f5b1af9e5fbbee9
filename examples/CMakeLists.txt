# Builds the examples against an installed Gallop:
#   cmake -S examples -B build/examples -DCMAKE_PREFIX_PATH=<Gallop's install prefix>
#   cmake --build build/examples
cmake_minimum_required(VERSION 3.25)
project(gallop_examples LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(Gallop 0.1 REQUIRED)

add_executable(compare compare.cc)
target_link_libraries(compare PRIVATE gallop::gallop)
