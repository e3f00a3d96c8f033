"""The test suite, a package so that ``tests.helpers`` imports the same from any directory and any
pytest rootdir (unit/ and integration/ mirror the library and the commands)."""
