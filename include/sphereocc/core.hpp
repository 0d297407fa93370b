// The vocabulary every area shares: the thread pool, enum names.
#pragma once

#include "sphereocc/core/enum_names.hpp"
#include "sphereocc/core/thread_pool.hpp"
