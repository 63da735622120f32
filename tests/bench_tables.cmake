# The bench's table scripts (bench/*.py) on made-up sweeps.
add_test(NAME test_glass_tables COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/glass_tables_check.py
         ${CMAKE_SOURCE_DIR})
set_tests_properties(test_glass_tables PROPERTIES TIMEOUT 60)
