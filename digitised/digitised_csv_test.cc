#include "digitised/digitised_csv.h"

#include <gtest/gtest.h>
