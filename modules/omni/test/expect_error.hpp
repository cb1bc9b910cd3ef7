// Checks of the error a call raises, shared by the tests: bad input must give a cv::Exception whose message says
// what was wrong.
#pragma once

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <functional>
#include <string>

namespace omni_test {

//! The message of the cv::Exception f throws, or "no exception".
inline std::string errorOf(const std::function<void()>& f)
{
    try {
        f();
    } catch (const cv::Exception& e) {
        return e.what();
    }
    return "no exception";
}

//! Expects f to throw a cv::Exception whose message contains text.
inline void expectThrowsWith(const std::function<void()>& f, const std::string& text)
{
    try {
        f();
        ADD_FAILURE() << "expected a cv::Exception mentioning \"" << text << "\"";
    } catch (const cv::Exception& e) {
        EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
}

} // namespace omni_test
