#include "footage/case_file.h"

#include <gtest/gtest.h>
