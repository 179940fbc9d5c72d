#include <deepsig/deepsig.hpp>

int deepsig_odr_b() { return DEEPSIG_VERSION; }
