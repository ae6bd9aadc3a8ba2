cmake_minimum_required(VERSION 3.12)
project(fastsim)
# Message-only: the original practical's scripts import `from fastsim.srv import *`. srv/Teleport.srv is a
# link to navstrat_sim's, so the definition (and its md5) is navstrat_sim/Teleport's, written once.
find_package(catkin REQUIRED COMPONENTS message_generation)
add_service_files(FILES Teleport.srv)
generate_messages()
catkin_package(CATKIN_DEPENDS message_runtime)
