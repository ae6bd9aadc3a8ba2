cmake_minimum_required(VERSION 3.12)
project(navstrat_sim)
find_package(catkin REQUIRED COMPONENTS message_generation std_msgs)
catkin_python_setup()
add_message_files(FILES TickDone.msg)
add_service_files(FILES Teleport.srv)
generate_messages(DEPENDENCIES std_msgs)
# Puts the project's venv first on PATH in every shell that sources the
# workspace, so `python3` there can import rospy, pybullet and the cores.
catkin_add_env_hooks(50.navstrat_venv SHELLS sh DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/env-hooks)
catkin_package(CATKIN_DEPENDS message_runtime std_msgs)
catkin_install_python(PROGRAMS scripts/simu_fastsim scripts/export_world
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY launch worlds DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
