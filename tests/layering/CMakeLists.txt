# The layering of core (core/CMakeLists.txt) enforced twice:
# - by the linker: one executable per floor links that floor's whole archive and nothing but
#   its declared dependencies, so any reference to a symbol of a higher floor is an undefined
#   reference and the build fails;
# - by check_layering.sh (a test): every #include of core/ points to the same or a lower
#   floor, the server includes no evaluation code, core no generated protobuf or gRPC code,
#   no server source is over 500 lines, and no test or core file includes bench/.
foreach(floor ${FUZZYGEO_CORE_FLOORS} eval)
  add_executable(link_check_${floor} empty_main.cc)
  target_link_libraries(link_check_${floor} PRIVATE "$<LINK_LIBRARY:WHOLE_ARCHIVE,fuzzygeo_${floor}>")
endforeach()
add_test(NAME Layering.IncludesFollowTheFloors
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_layering.sh ${PROJECT_SOURCE_DIR})
