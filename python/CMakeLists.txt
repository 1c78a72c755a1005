# The calmride Python module: bindings only (conversion of values), every
# computation is the C++ libraries'. Built into build/python/ (import with
# PYTHONPATH=build/python); `cmake --install build` puts it into the
# interpreter's site directory.
pybind11_add_module(calmride_python MODULE NO_EXTRAS src/module.cpp)
set_target_properties(calmride_python PROPERTIES OUTPUT_NAME calmride LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(calmride_python PRIVATE calmride_app calmride_planner_ipopt calmride_warnings)
install(TARGETS calmride_python LIBRARY DESTINATION ${Python3_SITEARCH})
