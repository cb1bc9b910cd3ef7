// Tests of the strict command-line numbers (cli_parse.hpp): vectors of exactly their size, NaN and inf refused
// with the flag named, readable numbers in messages, unsigned integers without a sign.
#include "cli_parse.hpp"

#include <opencv2/core.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <functional>

using namespace cvomni::tools;

namespace {

std::string errorOf(const std::function<void()>& f)
{
    try {
        f();
    } catch (const cv::Exception& e) {
        return e.err;
    }
    return "";
}

/** The message of a CLI11 parse of args, empty when it parses. */
std::string parseError(CLI::App& app, std::vector<std::string> args)
{
    std::reverse(args.begin(), args.end());  // CLI11 takes them last first
    try {
        app.parse(args);
    } catch (const CLI::ParseError& e) {
        return e.what();
    }
    return "";
}

} // namespace

TEST(CliParse, VectorsHaveExactlyTheirComponents)
{
    EXPECT_EQ(parseVector("1,2", "--center", 2, "CX,CY"), (std::vector<double>{1, 2}));
    EXPECT_EQ(parseVector("0.1,-2e-3,3", "--start", 3, "X,Y,Z"), (std::vector<double>{0.1, -2e-3, 3}));
    for (const char* bad : {"1,2,3", "20", "", "1,", ",1", "1,,2", "1;2", "1,2x", " 1,2"}) {
        const std::string err = errorOf([&] { parseVector(bad, "--center", 2, "CX,CY"); });
        EXPECT_EQ(err.rfind("--center", 0), 0u) << bad << ": " << err;
    }
    EXPECT_NE(errorOf([&] { parseVector("0.1,0.2", "--start", 3, "X,Y,Z"); }).find("--start must be X,Y,Z"),
              std::string::npos);
}

TEST(CliParse, NanAndInfAreRefusedNamingTheFlag)
{
    for (const char* bad : {"nan", "NaN", "-nan", "inf", "-inf", "infinity", "1e999"}) {
        const std::string err = errorOf([&] { parseNumber(bad, "--radius"); });
        EXPECT_EQ(err.rfind("--radius: ", 0), 0u) << bad << ": " << err;
    }
    EXPECT_NE(errorOf([&] { parseVector("nan,nan", "--center", 2, "CX,CY"); }).find("NaN"), std::string::npos);
    EXPECT_EQ(parseNumber("1e-320", "--x"), 1e-320);  // a denormal is a finite number
    EXPECT_EQ(parseNumber("-0.5", "--x"), -0.5);
}

TEST(CliParse, Cli11OptionsOfTypeFloatAreAllChecked)
{
    CLI::App app;
    double radius = 0, step = 0;
    float f = 0;
    int n = 0;
    app.add_option("--radius", radius);
    app.add_option("--step", step);
    app.add_option("--f", f);
    app.add_option("--n", n);
    requireFiniteFloats(app);
    EXPECT_NE(parseError(app, {"--radius", "nan"}).find("--radius"), std::string::npos);
    EXPECT_NE(parseError(app, {"--step", "inf"}).find("--step"), std::string::npos);
    EXPECT_NE(parseError(app, {"--f", "nan"}).find("--f"), std::string::npos);
    EXPECT_EQ(parseError(app, {"--radius", "3.5", "--n", "4"}), "");
    EXPECT_EQ(radius, 3.5);
}

TEST(CliParse, RangesPrintReadableNumbers)
{
    CLI::App app;
    double t = 0;
    unsigned long long seed = 0;
    int gap = 1;
    app.add_option("--threshold", t)->check(numberIn(0, 1000, true));
    app.add_option("--seed", seed)->check(integerIn(0, 1LL << 62));
    app.add_option("--max-gap", gap)->check(integerIn(1, 1000));
    const std::string e1 = parseError(app, {"--threshold", "1e308"});
    EXPECT_NE(e1.find("--threshold"), std::string::npos) << e1;
    EXPECT_NE(e1.find("1e+308"), std::string::npos) << e1;
    EXPECT_LT(e1.size(), 120u) << e1;  // no 300-digit numbers
    EXPECT_NE(parseError(app, {"--seed", "-1"}).find("--seed"), std::string::npos);
    const std::string e2 = parseError(app, {"--max-gap", "0"});
    EXPECT_NE(e2.find("--max-gap"), std::string::npos) << e2;
    EXPECT_LT(e2.size(), 120u) << e2;
    EXPECT_EQ(parseError(app, {"--threshold", "2", "--seed", "5", "--max-gap", "3"}), "");
    EXPECT_EQ(formatNumber(1e308), "1e+308");
    const std::string e3 = errorOf([] { checkRange(1e308, "--turntable-radius", 0, 100, false, false, "m"); });
    EXPECT_EQ(e3, "--turntable-radius must be in [0, 100] m (got 1e+308)");
}
