// A shared library that is no law plugin at all.
extern "C" int some_other_function() { return 42; }
