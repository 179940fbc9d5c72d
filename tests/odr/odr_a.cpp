// ODR test: this file and odr_b.cpp both include every header; linking them together fails
// if any header defines a non-inline function or a non-inline variable.
#include <deepsig/deepsig.hpp>

#include <gtest/gtest.h>

int deepsig_odr_b();

TEST(Odr, TwoTranslationUnitsLink) { EXPECT_EQ(deepsig_odr_b(), DEEPSIG_VERSION); }
