// doctest from Debian (doctest-dev: <doctest/doctest.h>) or from PlatformIO (<doctest.h>).
#pragma once
#if __has_include(<doctest/doctest.h>)
#include <doctest/doctest.h>
#else
#include <doctest.h>
#endif
