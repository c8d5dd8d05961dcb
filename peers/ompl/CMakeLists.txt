cmake_minimum_required(VERSION 3.13)
project(quadplan_ompl CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# Debian's libompl-dev (1.5.x) installs /usr/share/ompl/cmake/omplConfig.cmake.
find_package(ompl 1.5 REQUIRED)
find_package(Boost REQUIRED)

add_executable(quadplan_ompl quadplan_ompl.cpp)
target_include_directories(quadplan_ompl PRIVATE ${OMPL_INCLUDE_DIRS} ${Boost_INCLUDE_DIRS})
target_link_libraries(quadplan_ompl PRIVATE ${OMPL_LIBRARIES})
target_compile_options(quadplan_ompl PRIVATE -Wall -Wextra)
