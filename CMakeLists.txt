cmake_minimum_required(VERSION 3.16)
project(avatar_telemanip)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
add_compile_options(-Wall -Wextra)

set(ROS_COMPONENTS
  roscpp roslib nodelet pluginlib std_msgs std_srvs geometry_msgs sensor_msgs visualization_msgs
  dynamic_reconfigure diagnostic_updater tf2_ros interactive_markers rosgraph_msgs
  message_generation)
find_package(catkin REQUIRED COMPONENTS ${ROS_COMPONENTS})
find_package(Eigen3 REQUIRED)
find_package(Simbody REQUIRED)
find_package(urdfdom REQUIRED)
find_package(Threads REQUIRED)
find_package(yaml-cpp REQUIRED)

# ---------------------------------------------------------------- messages and reconfigure
file(GLOB MSG_FILES RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/msg CONFIGURE_DEPENDS msg/*.msg)
if(MSG_FILES)
  add_message_files(FILES ${MSG_FILES})
  generate_messages(DEPENDENCIES std_msgs geometry_msgs sensor_msgs)
endif()
file(GLOB CFG_FILES RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS cfg/*.cfg)
if(CFG_FILES)
  generate_dynamic_reconfigure_options(${CFG_FILES})
endif()

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES avatar_telemanip_plant avatar_telemanip_control avatar_telemanip_station
            avatar_telemanip_system
  CATKIN_DEPENDS roscpp roslib nodelet pluginlib std_msgs std_srvs geometry_msgs sensor_msgs
                 visualization_msgs dynamic_reconfigure diagnostic_updater tf2_ros
                 rosgraph_msgs message_runtime rviz
  DEPENDS EIGEN3 Simbody urdfdom)

# ---------------------------------------------------------------- ROS-free cores
# plant/ and control/ see no ROS include path: a ROS header there does not compile.
file(GLOB PLANT_SOURCES CONFIGURE_DEPENDS plant/*.cpp)
add_library(avatar_telemanip_plant ${PLANT_SOURCES})
target_include_directories(avatar_telemanip_plant PUBLIC include)
target_include_directories(avatar_telemanip_plant SYSTEM PUBLIC
  ${EIGEN3_INCLUDE_DIR} ${Simbody_INCLUDE_DIR} ${urdfdom_INCLUDE_DIRS})
target_link_libraries(avatar_telemanip_plant PUBLIC ${Simbody_LIBRARIES} ${urdfdom_LIBRARIES}
  Threads::Threads PRIVATE yaml-cpp)
# Debian builds Simbody without NDEBUG, and some of its inline classes (StateImpl's cache entries)
# change layout with NDEBUG: every translation unit that sees Simbody headers must be compiled
# without it, or realizeTopology() crashes. Only plant/urdf_chain.h includes Simbody, and no
# public header of plant/, control/ or station/ includes it, so the flag is private to the
# targets whose sources include it (a downstream Release build is unaffected). Eigen's own
# assertions stay off.
set(AT_SIMBODY_FLAGS -UNDEBUG)
target_compile_options(avatar_telemanip_plant PRIVATE ${AT_SIMBODY_FLAGS})
target_compile_options(avatar_telemanip_plant PUBLIC -DEIGEN_NO_DEBUG)

file(GLOB CONTROL_SOURCES CONFIGURE_DEPENDS control/*.cpp)
add_library(avatar_telemanip_control ${CONTROL_SOURCES})
target_include_directories(avatar_telemanip_control PUBLIC include)
target_link_libraries(avatar_telemanip_control PUBLIC avatar_telemanip_plant)

# station/: ROS-free composition of one station's parts (per arm the controller with its F/T tare,
# sensor correction, feedback numbering and recovery; the hands' parameters; parameter sources),
# used alike by the nodelets and by the synchronized whole-system simulation.
file(GLOB STATION_SOURCES CONFIGURE_DEPENDS station/*.cpp)
add_library(avatar_telemanip_station ${STATION_SOURCES})
target_include_directories(avatar_telemanip_station PUBLIC include)
target_link_libraries(avatar_telemanip_station PUBLIC avatar_telemanip_control PRIVATE yaml-cpp)
target_compile_options(avatar_telemanip_station PRIVATE ${AT_SIMBODY_FLAGS})

# system/: ROS-free composition of both stations (simulators, controllers, the link between
# them) for synchronized runs, evaluations and benchmarks.
file(GLOB SYSTEM_SOURCES CONFIGURE_DEPENDS system/*.cpp)
if(SYSTEM_SOURCES)
  add_library(avatar_telemanip_system ${SYSTEM_SOURCES})
  target_include_directories(avatar_telemanip_system PUBLIC include)
  target_link_libraries(avatar_telemanip_system PUBLIC avatar_telemanip_station PRIVATE yaml-cpp)
  set(AT_TOP_LIBRARY avatar_telemanip_system)
else()
  set(AT_TOP_LIBRARY avatar_telemanip_control)
endif()

# ---------------------------------------------------------------- nodelets
file(GLOB NODELET_SOURCES CONFIGURE_DEPENDS nodelets/*.cpp)
if(NODELET_SOURCES)
  add_library(avatar_telemanip_nodelets ${NODELET_SOURCES})
  target_include_directories(avatar_telemanip_nodelets PUBLIC include)
  target_include_directories(avatar_telemanip_nodelets SYSTEM PUBLIC ${catkin_INCLUDE_DIRS})
  target_link_libraries(avatar_telemanip_nodelets ${AT_TOP_LIBRARY} ${catkin_LIBRARIES})
  add_dependencies(avatar_telemanip_nodelets ${${PROJECT_NAME}_EXPORTED_TARGETS}
    ${catkin_EXPORTED_TARGETS})
  install(TARGETS avatar_telemanip_nodelets
    ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
endif()

# Debian's pluginlib 5 finds plugins through the ament resource index (see README, "Plugins").
include(cmake/ament_index.cmake)

# ---------------------------------------------------------------- generated URDFs
include(cmake/urdf.cmake)

# ---------------------------------------------------------------- programs
file(GLOB TOOL_SOURCES CONFIGURE_DEPENDS tools/*.cpp)
foreach(src ${TOOL_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} ${AT_TOP_LIBRARY})
  install(TARGETS ${name} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endforeach()

# ---------------------------------------------------------------- rviz panel
# avatar_telemanip/TuningPanel (rviz/): registered through the package.xml export, not the ament
# index (which would hide rviz's own displays from Debian's pluginlib).
if(NODELET_SOURCES)
  find_package(rviz REQUIRED)
  find_package(Qt5 REQUIRED COMPONENTS Widgets)
  set(CMAKE_AUTOMOC ON)
  add_library(avatar_telemanip_rviz rviz/tuning_panel.cpp
    include/avatar_telemanip/rviz/tuning_panel.h)
  target_include_directories(avatar_telemanip_rviz PUBLIC include)
  target_include_directories(avatar_telemanip_rviz SYSTEM PUBLIC ${catkin_INCLUDE_DIRS}
    ${rviz_INCLUDE_DIRS})
  target_link_libraries(avatar_telemanip_rviz ${catkin_LIBRARIES} ${rviz_LIBRARIES} Qt5::Widgets)
  add_dependencies(avatar_telemanip_rviz ${${PROJECT_NAME}_EXPORTED_TARGETS})
  set(CMAKE_AUTOMOC OFF)
  install(TARGETS avatar_telemanip_rviz
    ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
  install(FILES rviz_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
endif()

# evaluate_bag: the main job's figures of a recorded run (it reads bags: rosbag).
if(NODELET_SOURCES)
  find_package(rosbag REQUIRED)
  add_executable(evaluate_bag tools/ros/evaluate_bag.cpp)
  target_include_directories(evaluate_bag PRIVATE include)
  target_include_directories(evaluate_bag SYSTEM PRIVATE ${catkin_INCLUDE_DIRS}
    ${rosbag_INCLUDE_DIRS})
  target_link_libraries(evaluate_bag ${AT_TOP_LIBRARY} ${catkin_LIBRARIES} ${rosbag_LIBRARIES})
  add_dependencies(evaluate_bag ${${PROJECT_NAME}_EXPORTED_TARGETS} avatar_telemanip_urdfs)
  target_compile_definitions(evaluate_bag PRIVATE
    AVATAR_TELEMANIP_URDF_DIR="${AVATAR_TELEMANIP_URDF_OUT}")
  install(TARGETS evaluate_bag RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endif()

# ---------------------------------------------------------------- benchmarks
# Google Benchmark and orocos KDL (the reference the Simbody models are measured against) are
# test dependencies: the benchmarks build with the tests, and no library links them.
option(AVATAR_TELEMANIP_BENCHMARKS "build the benchmarks in bench/ (Google Benchmark, KDL)" ON)
if(CATKIN_ENABLE_TESTING)
  find_package(orocos_kdl REQUIRED)
  find_package(kdl_parser REQUIRED)
  file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS bench/*.cpp)
  if(AVATAR_TELEMANIP_BENCHMARKS AND BENCH_SOURCES)
    find_package(benchmark REQUIRED)
    foreach(src ${BENCH_SOURCES})
      get_filename_component(name ${src} NAME_WE)
      add_executable(${name} ${src})
      target_include_directories(${name} SYSTEM PRIVATE ${kdl_parser_INCLUDE_DIRS}
        ${orocos_kdl_INCLUDE_DIRS})
      target_link_libraries(${name} ${AT_TOP_LIBRARY} benchmark::benchmark
        ${kdl_parser_LIBRARIES} ${orocos_kdl_LIBRARIES})
      target_compile_definitions(${name} PRIVATE
        AVATAR_TELEMANIP_URDF_DIR="${AVATAR_TELEMANIP_URDF_OUT}")
      target_compile_options(${name} PRIVATE ${AT_SIMBODY_FLAGS})
    endforeach()
  endif()
endif()

# ---------------------------------------------------------------- tests
if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  # Every launch file parses and names packages, files and arguments that exist; the station
  # description is an include that needs its station.
  find_package(roslaunch REQUIRED)
  foreach(launch_file avatar_station operator_station rviz sim)
    roslaunch_add_file_check(launch/${launch_file}.launch)
  endforeach()
  foreach(station avatar operator)
    roslaunch_add_file_check(launch/description.launch station:=${station})
  endforeach()
  roslaunch_add_file_check(launch/bench)
  # The core tests link only their own layer (plant, control, station, system).
  foreach(layer plant control station system)
    file(GLOB LAYER_TESTS CONFIGURE_DEPENDS test/${layer}/test_*.cpp)
    foreach(src ${LAYER_TESTS})
      get_filename_component(name ${src} NAME_WE)
      catkin_add_gtest(${name} ${src} WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
      target_include_directories(${name} SYSTEM PRIVATE ${kdl_parser_INCLUDE_DIRS}
        ${orocos_kdl_INCLUDE_DIRS})
      target_link_libraries(${name} avatar_telemanip_${layer} ${kdl_parser_LIBRARIES}
        ${orocos_kdl_LIBRARIES} yaml-cpp GTest::gtest_main)
      target_compile_definitions(${name} PRIVATE
        AVATAR_TELEMANIP_URDF_DIR="${AVATAR_TELEMANIP_URDF_OUT}"
        AVATAR_TELEMANIP_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
      target_compile_options(${name} PRIVATE ${AT_SIMBODY_FLAGS})
      add_dependencies(${name} avatar_telemanip_urdfs)
    endforeach()
  endforeach()
  # gtests of the ROS side (generated dynamic_reconfigure headers, roscpp)
  file(GLOB ROS_GTESTS CONFIGURE_DEPENDS test/nodelets/test_*.cpp)
  foreach(src ${ROS_GTESTS})
    get_filename_component(name ${src} NAME_WE)
    catkin_add_gtest(${name} ${src} WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
    target_include_directories(${name} SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
    target_link_libraries(${name} ${AT_TOP_LIBRARY} ${catkin_LIBRARIES} GTest::gtest_main)
    add_dependencies(${name} ${${PROJECT_NAME}_EXPORTED_TARGETS})
  endforeach()
  file(GLOB ROSTESTS CONFIGURE_DEPENDS test/rostest/*.test)
  # The rviz panel's test is a gtest node of its own (Qt, off screen).
  list(REMOVE_ITEM ROSTESTS ${CMAKE_CURRENT_SOURCE_DIR}/test/rostest/tuning_panel.test)
  foreach(t ${ROSTESTS})
    add_rostest(${t})
  endforeach()
  add_rostest_gtest(test_tuning_panel test/rostest/tuning_panel.test
    test/rviz/test_tuning_panel.cpp)
  target_link_libraries(test_tuning_panel avatar_telemanip_rviz ${catkin_LIBRARIES}
    Qt5::Widgets)
  file(GLOB SCRIPT_TESTS CONFIGURE_DEPENDS test/scripts/test_*.py)
  foreach(t ${SCRIPT_TESTS})
    get_filename_component(name ${t} NAME_WE)
    catkin_run_tests_target("script" ${name} "script-${name}.xml"
      COMMAND "/usr/bin/python3 ${t} --junit ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/script-${name}.xml"
      DEPENDENCIES avatar_telemanip_urdfs)
  endforeach()
endif()

install(DIRECTORY include/ DESTINATION ${CATKIN_GLOBAL_INCLUDE_DESTINATION})
install(DIRECTORY launch config urdf scripts DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}
  USE_SOURCE_PERMISSIONS)
# The Python programs, for rosrun in an install space (with the system interpreter).
file(GLOB PYTHON_PROGRAMS CONFIGURE_DEPENDS scripts/*.py)
catkin_install_python(PROGRAMS ${PYTHON_PROGRAMS} DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(TARGETS avatar_telemanip_plant avatar_telemanip_control avatar_telemanip_station
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
if(TARGET avatar_telemanip_system)
  install(TARGETS avatar_telemanip_system
    ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
endif()
