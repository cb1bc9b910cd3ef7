// OCamCalib's calib_results.txt (Scaramuzza's toolbox, export_data.m; read by get_ocam_model in ocam_functions.cpp):
// five data lines, each after a comment line:
//   N pol_0 ... pol_{N-1}     cam2world: z = pol(rho), pol_0 < 0 (forward rays have z < 0 in OCamCalib's frame)
//   M invpol_0 ... invpol_{M-1}  world2cam: rho = invpol(atan(z / |(x, y)|))
//   xc yc                      the centre as row and column
//   c d e                      the affine [c d; e 1] acting on (row, column)
//   height width
// The centre's origin: current toolbox files say '"row" and "column", starting from 0 (C convention)': pixel centres
// at integers, cvomni's minus 0.5 (this is what cvomni writes). Older MATLAB files (any other centre comment) are
// 1-based (MATLAB's first pixel is 1): cvomni's plus 0.5. The signs are those of the MATLAB toolbox and its C code
// (pol_0 < 0); py-OCamCalib's JSON, whose polynomial points forward (a positive pol_0) and whose centre is
// (column, row), is another format.
#include "camera_format.hpp"

#include <cmath>
#include <sstream>

namespace cv {
namespace omni {
namespace io {
namespace {

const char* kPolComment = "#polynomial coefficients for the DIRECT mapping function";

bool detect(const std::string& text)
{
    return text.find(kPolComment) != std::string::npos;
}

std::vector<LensRecord> read(const std::string& text, const std::string& path)
{
    static const char* keys[5] = {"pol (DIRECT mapping)", "invpol (inverse mapping)", "center", "affine c d e",
                                  "image size"};
    std::istringstream in(text);
    std::string line;
    std::vector<std::vector<double>> data;
    bool zeroBased = false;
    while (data.size() < 5 && std::getline(in, line)) {
        if (!line.empty() && line.back() == '\r')
            line.pop_back();
        if (line.find_first_not_of(" \t") == std::string::npos)
            continue;
        if (line[line.find_first_not_of(" \t")] == '#') {
            if (data.size() == 2 && line.find("starting from 0") != std::string::npos)
                zeroBased = true;
            continue;
        }
        std::istringstream numbers(line);
        data.push_back(readNumbers(numbers, keys[data.size()], path));
    }
    if (data.size() < 5)
        fileError(path, keys[data.size()], "missing (the file ends early)");
    for (int k = 0; k < 2; ++k) {
        const std::vector<double>& p = data[k];
        if (p.empty() || p[0] != std::floor(p[0]) || p[0] < 1 || p[0] > 64 ||
            static_cast<size_t>(p[0]) != p.size() - 1)
            fileError(path, keys[k], "the count in front does not match the coefficients that follow");
    }
    if (data[2].size() != 2)
        fileError(path, keys[2], "needs 2 numbers (row, column)");
    if (data[3].size() != 3)
        fileError(path, keys[3], "needs 3 numbers");
    if (data[4].size() != 2)
        fileError(path, keys[4], "needs 2 numbers (height, width)");
    for (double s : data[4])
        if (s < 0 || s > 1e6 || s != std::floor(s))
            fileError(path, keys[4], "is not an image size in pixels");
    // cvomni convention from the file's origin.
    const double off = zeroBased ? -kOpenCVPixelOffset : -0.5;
    LensRecord r;
    r.model = "ocam";
    r.params = {data[2][0] + off, data[2][1] + off, data[3][0], data[3][1], data[3][2], data[0][0]};
    r.params.insert(r.params.end(), data[0].begin() + 1, data[0].end());
    r.params.insert(r.params.end(), data[1].begin() + 1, data[1].end());
    r.height = static_cast<int>(data[4][0]);
    r.width = static_cast<int>(data[4][1]);
    return {r};
}

std::string write(const LensRecord& r)
{
    const std::vector<double>& p = r.params;
    CV_Assert(p.size() >= 7);
    const int n = static_cast<int>(p[5]);
    CV_Assert(n >= 1 && 6 + n < static_cast<int>(p.size()));
    const int m = static_cast<int>(p.size()) - 6 - n;
    std::string s;
    s += std::string(kPolComment) + " (ocam_model.ss in MATLAB). These are used by cam2world\n\n";
    s += std::to_string(n);
    for (int i = 0; i < n; ++i)
        s += " " + numberText(p[6 + i]);
    s += " \n\n#polynomial coefficients for the inverse mapping function (ocam_model.invpol in MATLAB). These are used "
         "by world2cam\n\n";
    s += std::to_string(m);
    for (int i = 0; i < m; ++i)
        s += " " + numberText(p[6 + n + i]);
    s += " \n\n#center: \"row\" and \"column\", starting from 0 (C convention)\n\n";
    s += numberText(p[0] + kOpenCVPixelOffset) + " " + numberText(p[1] + kOpenCVPixelOffset) + "\n\n";
    s += "#affine parameters \"c\", \"d\", \"e\"\n\n";
    s += numberText(p[2]) + " " + numberText(p[3]) + " " + numberText(p[4]) + "\n\n";
    s += "#image size: \"height\" and \"width\"\n\n";
    s += std::to_string(r.height) + " " + std::to_string(r.width) + "\n\n";
    return s;
}

double held(const LensRecord&)
{
    return 180.0;
}

} // namespace

CameraFormat ocamcalibFormat()
{
    return {"ocamcalib", {"ocam"}, detect, read, write, held};
}

} // namespace io
} // namespace omni
} // namespace cv
