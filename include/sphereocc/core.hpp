// The vocabulary every area shares: enum names.
#pragma once

#include "sphereocc/core/enum_names.hpp"
