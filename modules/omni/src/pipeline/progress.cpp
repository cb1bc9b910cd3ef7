// The progress reports of the pipeline: what the callback of calibrateImages receives.
#include "pipeline/pipeline.hpp"

#include <cstdio>

namespace cv {
namespace omni {
namespace pipeline {

std::string fmt(const char* format, double x)
{
    char buf[64];
    std::snprintf(buf, sizeof buf, format, x);
    return buf;
}

void fail(const std::string& message)
{
    CV_Error(Error::StsError, message);
}

void Reporter::send(const CalibrateProgress& p) const
{
    if (callback_)
        callback_(p);
}

void Reporter::stage(const std::string& message)
{
    CalibrateProgress p;
    p.kind = CALIBRATE_STAGE;
    p.message = message;
    send(p);
}

namespace {

/** The report of item k of n. */
CalibrateProgress itemReport(int k, int n, const std::string& message)
{
    CalibrateProgress p;
    p.kind = CALIBRATE_ITEM;
    p.message = message;
    p.item = k;
    p.count = n;
    return p;
}

} // namespace

void Reporter::item(int k, int n, const std::string& message, bool line)
{
    CalibrateProgress p = itemReport(k, n, message);
    p.line = line;
    send(p);
}

void Reporter::tick(int k, int n, const std::string& message, bool force)
{
    CalibrateProgress p = itemReport(k, n, message);
    p.timed = true;
    p.force = force;
    p.elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    send(p);
}

void Reporter::warn(const std::string& message)
{
    warnings_.push_back(message);
    CalibrateProgress p;
    p.kind = CALIBRATE_WARNING;
    p.message = message;
    send(p);
}

} // namespace pipeline
} // namespace omni
} // namespace cv
