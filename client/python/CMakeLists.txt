# The Python package `fuzzygeo` in ${PROJECT_BINARY_DIR}/python (PYTHONPATH=build/python): the
# sources of client/python/fuzzygeo copied there, and the protobuf and gRPC stubs of proto/
# generated beside them by protoc with Debian's grpc_python_plugin (protobuf-compiler-grpc).
# Runtime: Debian's python3-grpcio, python3-protobuf, python3-numpy.
find_program(FUZZYGEO_GRPC_PYTHON_PLUGIN grpc_python_plugin REQUIRED)
set(FUZZYGEO_PYTHON_DIR ${PROJECT_BINARY_DIR}/python CACHE INTERNAL "")
set(proto_root ${PROJECT_SOURCE_DIR}/proto)
set(protos fuzzygeo/v1/service.proto fuzzygeo/health/v1/health.proto)
set(stubs)
set(proto_files)
foreach(proto ${protos})
  string(REGEX REPLACE "\\.proto$" "" base ${proto})
  list(APPEND stubs ${FUZZYGEO_PYTHON_DIR}/${base}_pb2.py ${FUZZYGEO_PYTHON_DIR}/${base}_pb2_grpc.py)
  list(APPEND proto_files ${proto_root}/${proto})
endforeach()
add_custom_command(
  OUTPUT ${stubs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${FUZZYGEO_PYTHON_DIR}
  COMMAND protobuf::protoc -I ${proto_root} --python_out=${FUZZYGEO_PYTHON_DIR}
          --grpc_out=${FUZZYGEO_PYTHON_DIR}
          --plugin=protoc-gen-grpc=${FUZZYGEO_GRPC_PYTHON_PLUGIN} ${protos}
  # Regular packages for the generated folders (fuzzygeo/ itself is the copied source package).
  COMMAND ${CMAKE_COMMAND} -E touch ${FUZZYGEO_PYTHON_DIR}/fuzzygeo/v1/__init__.py
          ${FUZZYGEO_PYTHON_DIR}/fuzzygeo/health/__init__.py
          ${FUZZYGEO_PYTHON_DIR}/fuzzygeo/health/v1/__init__.py
  WORKING_DIRECTORY ${proto_root}
  DEPENDS ${proto_files}
  COMMENT "Python stubs of proto/ in ${FUZZYGEO_PYTHON_DIR}"
  VERBATIM)

file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzzygeo/*.py)
set(copies)
foreach(source ${sources})
  get_filename_component(name ${source} NAME)
  set(copy ${FUZZYGEO_PYTHON_DIR}/fuzzygeo/${name})
  add_custom_command(OUTPUT ${copy} COMMAND ${CMAKE_COMMAND} -E copy ${source} ${copy}
                     DEPENDS ${source} VERBATIM)
  list(APPEND copies ${copy})
endforeach()
add_custom_target(fuzzygeo_python ALL DEPENDS ${stubs} ${copies})
