// Strict parsing of the tools' command-line numbers: a number is finite (NaN and inf refused), a vector has
// exactly its number of components, an integer that must not be negative has no sign, and every message names
// its own flag and prints numbers readably (%g, never 300 digits).
#ifndef CVOMNI_TOOLS_CLI_PARSE_HPP
#define CVOMNI_TOOLS_CLI_PARSE_HPP

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace cvomni {
namespace tools {

/** x printed as %g (6 significant digits). */
std::string formatNumber(double x);

/** The finite number the whole of text spells; cv::Exception "<flag>: ..." otherwise. */
double parseNumber(const std::string& text, const std::string& flag);

/** Exactly n finite numbers separated by commas ("1,2,3"), e.g. n = 3 and components = "X,Y,Z" for a point;
cv::Exception naming flag otherwise (with too few or too many components, a NaN, an empty component). */
std::vector<double> parseVector(const std::string& text, const std::string& flag, int n,
                                const std::string& components);

/** Throws cv::Exception "<flag> must be in [lo, hi] ..." unless lo <= x <= hi (open ends with loOpen, hiOpen). */
void checkRange(double x, const std::string& flag, double lo, double hi, bool loOpen = false, bool hiOpen = false,
                const std::string& unit = "");

/** CLI11 check: the value is a finite number (the message names the flag: CLI11 prefixes it). */
CLI::Validator finiteNumber();
/** CLI11 check: a finite number in [lo, hi] (open ends with loOpen, hiOpen), printed with %g. */
CLI::Validator numberIn(double lo, double hi, bool loOpen = false, bool hiOpen = false);
/** CLI11 check: an integer of decimal digits only, in [lo, hi] (no sign, so -1 is refused for an unsigned). */
CLI::Validator integerIn(long long lo, long long hi);

/** Adds finiteNumber() to every option of app (and its subcommands) whose type is a floating-point number, so that
NaN and inf are refused for every float flag, those added later included. Call after the options are added. */
void requireFiniteFloats(CLI::App& app);

} // namespace tools
} // namespace cvomni

#endif
