# Builds planner._bridge._core: Pinocchio's templated algorithms instantiated on casadi::SX.
# Every dependency comes from the Python build environment's wheels (pin, casadi, cmeel-eigen,
# cmeel-urdfdom-headers), located by asking the build interpreter; nothing is taken from the system.
cmake_minimum_required(VERSION 3.18)
project(planner_bridge LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)

execute_process(
  COMMAND "${Python_EXECUTABLE}" -c "import nanobind; print(nanobind.cmake_dir())"
  OUTPUT_VARIABLE nanobind_ROOT OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
find_package(nanobind CONFIG REQUIRED)

# casadi: headers and libcasadi inside the casadi package directory.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c "import casadi, os; print(os.path.dirname(casadi.__file__))"
  OUTPUT_VARIABLE CASADI_DIR OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
# cmeel prefix: four directories above pinocchio/__init__.py
# (<site-packages>/cmeel.prefix/lib/python3.x/site-packages/pinocchio/__init__.py).
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
          "import pinocchio, pathlib; print(pathlib.Path(pinocchio.__file__).parents[4])"
  OUTPUT_VARIABLE CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
message(STATUS "planner bridge: casadi in ${CASADI_DIR}, cmeel prefix ${CMEEL_PREFIX}")

find_library(CASADI_LIB casadi PATHS "${CASADI_DIR}" NO_DEFAULT_PATH REQUIRED)
find_library(PINOCCHIO_PARSERS_LIB pinocchio_parsers PATHS "${CMEEL_PREFIX}/lib" NO_DEFAULT_PATH REQUIRED)
find_library(PINOCCHIO_DEFAULT_LIB pinocchio_default PATHS "${CMEEL_PREFIX}/lib" NO_DEFAULT_PATH REQUIRED)

nanobind_add_module(_core NB_STATIC
  src/module.cpp
  src/forward_dynamics.cpp
  src/inverse_dynamics.cpp
  src/mass_and_energy.cpp
  src/kinematics.cpp
  src/plant.cpp
  src/closed_loop.cpp)

target_include_directories(_core SYSTEM PRIVATE
  "${CMEEL_PREFIX}/include"
  "${CMEEL_PREFIX}/include/eigen3"
  "${CMEEL_PREFIX}/include/urdfdom_headers"
  "${CASADI_DIR}/include")
# Pinocchio's own interface definitions (see its pinocchioTargets.cmake).
target_compile_definitions(_core PRIVATE
  BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS
  BOOST_MPL_LIMIT_LIST_SIZE=30
  BOOST_MPL_LIMIT_VECTOR_SIZE=30
  BOOST_FUSION_INVOKE_MAX_ARITY=12
  PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION
  PINOCCHIO_WITH_URDFDOM
  # The bridge's joint collection (src/bridge.hpp) has no mimic joint: Pinocchio's
  # boost::get<JointModelMimic> then returns null instead of failing to compile.
  BOOST_VARIANT_USE_RELAXED_GET_BY_DEFAULT
  PINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3
  PINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0
  PINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0)
# The module only builds expression graphs once per robot: -O1 keeps the compile at minutes.
target_compile_options(_core PRIVATE -O1 -w)
# The numeric plant and the compiled closed loop run per step: optimized.
set_source_files_properties(src/plant.cpp src/closed_loop.cpp PROPERTIES COMPILE_OPTIONS "-O2")
find_package(Threads REQUIRED)  # the compiled closed loop's batches
target_link_libraries(_core PRIVATE Threads::Threads "${CASADI_LIB}" "${PINOCCHIO_PARSERS_LIB}" "${PINOCCHIO_DEFAULT_LIB}")

# Installed as <site-packages>/planner/_bridge/_core*.so, next to <site-packages>/casadi and
# <site-packages>/cmeel.prefix/lib.
set_target_properties(_core PROPERTIES
  INSTALL_RPATH "$ORIGIN/../../casadi;$ORIGIN/../../cmeel.prefix/lib"
  BUILD_WITH_INSTALL_RPATH OFF)
install(TARGETS _core LIBRARY DESTINATION planner/_bridge)

# The built-in URDFs travel with a wheel (an editable install reads them from the source tree).
install(DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/../../models/urdf" DESTINATION planner/_models)
