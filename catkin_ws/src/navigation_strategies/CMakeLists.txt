cmake_minimum_required(VERSION 3.12)
project(navigation_strategies)
find_package(catkin REQUIRED COMPONENTS message_generation std_msgs)
catkin_python_setup()
add_message_files(FILES Channel.msg Trial.msg QUpdate.msg Choice.msg RunInfo.msg)
generate_messages(DEPENDENCIES std_msgs)
catkin_package(CATKIN_DEPENDS message_runtime std_msgs)
# scripts/ holds only thin shims and CLIs; each becomes a rosrun-able relay.
file(GLOB NAVSTRAT_SCRIPTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scripts/*)
catkin_install_python(PROGRAMS ${NAVSTRAT_SCRIPTS}
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
