cmake_minimum_required(VERSION 3.12)
project(subsomption)
# Message-only: the original practical's scripts import `from subsomption.msg import Channel`. msg/Channel.msg is
# a link to navigation_strategies', so the definition (and its md5) is navigation_strategies/Channel's, written once.
find_package(catkin REQUIRED COMPONENTS message_generation)
add_message_files(FILES Channel.msg)
generate_messages()
catkin_package(CATKIN_DEPENDS message_runtime)
