gallop_add_test(types_test SOURCES types_test.cc LIBS gallop_types)
