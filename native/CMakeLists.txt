cmake_minimum_required(VERSION 3.18)
project(quadarm_native LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(Python 3.11 COMPONENTS Interpreter Development.Module REQUIRED)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)

# Pinocchio, Boost and Eigen as the `pin` / `cmeel-eigen` wheels install them (the cmeel prefix).
# Pinocchio's own CMake package asks for its build-time dependencies (urdfdom headers, coal's),
# which the runtime wheels do not ship, so the target is described here: the include path, the
# compile definitions of pinocchio::pinocchio_default (the same Boost.MPL limits, hence the same
# joint variant and Model layout; the explicit template instantiation, hence the library's own
# compiled algorithms and their bits), and the two shared libraries.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
    "import pathlib, sysconfig; print(pathlib.Path(sysconfig.get_paths()['purelib']) / 'cmeel.prefix')"
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE CMEEL_PREFIX)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c "import pinocchio; print(pinocchio.__version__)"
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE PIN_PY_VERSION)
message(STATUS "quadarm_native: cmeel prefix ${CMEEL_PREFIX}, pinocchio ${PIN_PY_VERSION}")
foreach(path include/pinocchio include/eigen3/Eigen lib/libpinocchio_default.so)
  if(NOT EXISTS "${CMEEL_PREFIX}/${path}")
    message(FATAL_ERROR "quadarm_native: ${CMEEL_PREFIX}/${path} not found; install `pin` and `cmeel-eigen` first")
  endif()
endforeach()
file(GLOB BOOST_PYTHON "${CMEEL_PREFIX}/lib/libboost_python3*.so")

nanobind_add_module(quadarm_native NB_STATIC NOMINSIZE src/quadarm_native.cpp)
target_include_directories(quadarm_native SYSTEM PRIVATE "${CMEEL_PREFIX}/include" "${CMEEL_PREFIX}/include/eigen3")
target_compile_definitions(quadarm_native PRIVATE
  PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION PINOCCHIO_WITH_COLLISION
  BOOST_MPL_LIMIT_LIST_SIZE=30 BOOST_MPL_LIMIT_VECTOR_SIZE=30
  BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS BOOST_FUSION_INVOKE_MAX_ARITY=12
  QUADARM_PIN_PY_VERSION="${PIN_PY_VERSION}")
target_link_libraries(quadarm_native PRIVATE "${CMEEL_PREFIX}/lib/libpinocchio_default.so" ${BOOST_PYTHON})
set_target_properties(quadarm_native PROPERTIES INSTALL_RPATH "$ORIGIN/cmeel.prefix/lib")
install(TARGETS quadarm_native LIBRARY DESTINATION .)
