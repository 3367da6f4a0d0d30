// Numbers in messages, catalogues and file names: integers without a decimal point ("1", not
// "1.0"), everything else in the shortest form that reads back to the same double.
#pragma once

#include <string>

namespace scatree {

std::string format_number(double value);

}  // namespace scatree
