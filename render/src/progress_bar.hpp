// The progress bar of omni_render (stderr): the share of the work done, the frame, the time so far.
#ifndef CVOMNI_RENDER_PROGRESS_BAR_HPP
#define CVOMNI_RENDER_PROGRESS_BAR_HPP

#include <chrono>
#include <cstdio>
#include <string>

namespace cvomni {
namespace render {

class ProgressBar {
public:
    ProgressBar(bool enabled, int frames) : enabled_(enabled), frames_(frames), start_(clock::now()) {}
    void update(int frame, int done, int total)
    {
        if (!enabled_)
            return;
        const double f = (frame + double(done) / total) / frames_;
        const int percent = int(f * 100 + 0.5);
        if (percent == last_ && done != total)
            return; // redraw only when the percentage changes
        last_ = percent;
        const int width = 30, fill = int(f * width + 0.5);
        const double el = std::chrono::duration<double>(clock::now() - start_).count();
        std::fprintf(stderr, "\romni_render [%.*s%*s] %3d%%  frame %d/%d  %.1fs", fill,
                     "##############################", width - fill, "", int(f * 100 + 0.5), frame + 1, frames_, el);
        std::fflush(stderr);
    }
    void message(const std::string& m)
    {
        if (!enabled_)
            return;
        std::fprintf(stderr, "\r%-78s", m.c_str());
        std::fflush(stderr);
    }
    void finish()
    {
        if (enabled_)
            std::fprintf(stderr, "\n");
    }

private:
    using clock = std::chrono::steady_clock;
    bool enabled_;
    int frames_;
    int last_ = -1;
    clock::time_point start_;
};

} // namespace render
} // namespace cvomni

#endif
