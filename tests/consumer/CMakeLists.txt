# A tiny outside project: find_package(terranav) from an install prefix and link the umbrella.
cmake_minimum_required(VERSION 3.25)
project(terranav_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(terranav 0.1 REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE terranav::terranav)
