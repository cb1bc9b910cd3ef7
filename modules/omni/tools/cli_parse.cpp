#include "cli_parse.hpp"

#include <opencv2/core.hpp>

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace cvomni {
namespace tools {

namespace {

/** Empty on success (x set), else why text is not a finite number. */
std::string toNumber(const std::string& text, double& x)
{
    if (text.empty())
        return "an empty value is not a number";
    const char* s = text.c_str();
    char* end = nullptr;
    errno = 0;
    x = std::strtod(s, &end);
    if (end == s || *end != '\0' || std::isspace(static_cast<unsigned char>(text[0])))
        return "'" + text + "' is not a number";
    if (std::isnan(x))
        return "'" + text + "' is not a number (NaN is refused)";
    if (!std::isfinite(x) || (errno == ERANGE && std::fabs(x) > 1))
        return "'" + text + "' is not a finite number";
    return "";
}

std::string rangeText(double lo, double hi, bool loOpen, bool hiOpen)
{
    return std::string(loOpen ? "(" : "[") + formatNumber(lo) + ", " + formatNumber(hi) + (hiOpen ? ")" : "]");
}

bool inRange(double x, double lo, double hi, bool loOpen, bool hiOpen)
{
    return (loOpen ? x > lo : x >= lo) && (hiOpen ? x < hi : x <= hi);
}

} // namespace

std::string formatNumber(double x)
{
    return cv::format("%g", x);
}

double parseNumber(const std::string& text, const std::string& flag)
{
    double x = 0;
    const std::string why = toNumber(text, x);
    if (!why.empty())
        CV_Error(cv::Error::StsBadArg, flag + ": " + why);
    return x;
}

std::vector<double> parseVector(const std::string& text, const std::string& flag, int n,
                                const std::string& components)
{
    const std::string expect = flag + " must be " + components + " (" + std::to_string(n) +
                               " finite numbers separated by commas)";
    std::vector<std::string> items;
    size_t start = 0;
    for (;;) {
        const size_t comma = text.find(',', start);
        items.push_back(text.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
        if (comma == std::string::npos)
            break;
        start = comma + 1;
    }
    if (int(items.size()) != n)
        CV_Error(cv::Error::StsBadArg, expect + "; got " + std::to_string(items.size()) + " in '" + text + "'");
    std::vector<double> v;
    for (const std::string& item : items) {
        double x = 0;
        const std::string why = toNumber(item, x);
        if (!why.empty())
            CV_Error(cv::Error::StsBadArg, expect + "; in '" + text + "', " + why);
        v.push_back(x);
    }
    return v;
}

void checkRange(double x, const std::string& flag, double lo, double hi, bool loOpen, bool hiOpen,
                const std::string& unit)
{
    if (!inRange(x, lo, hi, loOpen, hiOpen))
        CV_Error(cv::Error::StsOutOfRange, flag + " must be in " + rangeText(lo, hi, loOpen, hiOpen) +
                                               (unit.empty() ? "" : " " + unit) + " (got " + formatNumber(x) + ")");
}

CLI::Validator finiteNumber()
{
    return CLI::Validator(
        [](std::string& s) {
            double x = 0;
            return toNumber(s, x);
        },
        "FINITE", "finite");
}

CLI::Validator numberIn(double lo, double hi, bool loOpen, bool hiOpen)
{
    const std::string range = rangeText(lo, hi, loOpen, hiOpen);
    return CLI::Validator(
        [=](std::string& s) {
            double x = 0;
            const std::string why = toNumber(s, x);
            if (!why.empty())
                return why;
            if (!inRange(x, lo, hi, loOpen, hiOpen))
                return "must be in " + range + " (got " + formatNumber(x) + ")";
            return std::string();
        },
        "in " + range, "numberIn");
}

CLI::Validator integerIn(long long lo, long long hi)
{
    const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    return CLI::Validator(
        [=](std::string& s) {
            const bool negative = !s.empty() && s[0] == '-' && lo < 0;
            const std::string digits = negative ? s.substr(1) : s;
            if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos)
                return "must be an integer in " + range + " (got '" + s + "')";
            errno = 0;
            const long long x = std::strtoll(s.c_str(), nullptr, 10);
            if (errno == ERANGE || x < lo || x > hi)
                return "must be an integer in " + range + " (got " + s + ")";
            return std::string();
        },
        "integer in " + range, "integerIn");
}

void requireFiniteFloats(CLI::App& app)
{
    for (CLI::Option* o : app.get_options())
        if (o->get_type_name() == "FLOAT")
            o->check(finiteNumber());
    for (CLI::App* sub : app.get_subcommands({}))
        requireFiniteFloats(*sub);
}

} // namespace tools
} // namespace cvomni
