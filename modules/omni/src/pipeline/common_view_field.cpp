// The view field of the lens, common to all frames (one lens took them): given, or the median of the frames' own
// (detectViewField), or of the frames together (ViewFieldSequence) when too few show the rim; and the pixels the
// features may use.
#include "pipeline/pipeline.hpp"

#include <algorithm>
#include <cmath>

namespace cv {
namespace omni {
namespace pipeline {

namespace {

double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string fieldText(const ViewField& vf)
{
    return "centre (" + fmt("%.2f", vf.center.x) + ", " + fmt("%.2f", vf.center.y) + "), radius " +
           fmt("%.2f", vf.radius);
}

/** Reads every image once: checks that it decodes and that all have one size (before any long work), and detects
the view field in each when `detect`. Returns the fields (`ok` marks the frames where one was found). */
std::vector<ViewField> readAllImages(const std::vector<Frame>& frames, bool detect, uint64_t maxPixels,
                                     std::vector<char>& ok, Size& size, const Mat& mask, const Mat& fieldMask,
                                     ViewFieldSequence& seq, Reporter& reporter)
{
    ViewFieldParams params;
    params.mask = fieldMask;
    reporter.stage("reading " + std::to_string(frames.size()) + " images" +
                   (detect ? " and detecting the view field in every one" : ""));
    std::vector<ViewField> fields(frames.size());
    ok.assign(frames.size(), 0);
    const int n = static_cast<int>(frames.size());
    for (size_t k = 0; k < frames.size(); ++k) {
        const Mat img = readImage(frames, k, size, maxPixels);
        if (!mask.empty() && mask.size() != size)
            fail("the mask is " + std::to_string(mask.cols) + "x" + std::to_string(mask.rows) +
                 " but the images are " + std::to_string(size.width) + "x" + std::to_string(size.height));
        seq.add(img);
        if (!detect) {
            reporter.item(static_cast<int>(k + 1), n, frames[k].name(), false);
            continue;
        }
        try {
            fields[k] = detectViewField(img, params);
            ok[k] = 1;
            reporter.item(static_cast<int>(k + 1), n,
                          frames[k].name() + ": " + fieldText(fields[k]) + (fields[k].elliptic ? " (elliptic)" : ""));
        } catch (const Exception& e) {
            reporter.warn("no view field found in '" + frames[k].name() + "': " + e.err);
        }
    }
    return fields;
}

/** True when the mask is zero on nearly all (95 %) of the image border: it masks the outside of the view field too,
and the dark border the detection of the view field needs. */
bool masksTheOutside(const Mat& mask)
{
    if (mask.empty())
        return false;
    const int w = mask.cols, h = mask.rows;
    const int border = countNonZero(mask.row(0) == 0) + countNonZero(mask.row(h - 1) == 0) +
                       countNonZero(mask.col(0) == 0) + countNonZero(mask.col(w - 1) == 0);
    return border >= 0.95 * 2 * (w + h);
}

/** The view field of the frames together (ViewFieldSequence::detect), where the frames one by one give none. */
ViewField jointViewField(const ViewFieldSequence& seq, const Mat& mask, const std::string& why, Reporter& reporter)
{
    ViewFieldParams params;
    params.mask = mask;
    ViewField vf;
    try {
        vf = seq.detect(params);
    } catch (const Exception& e) {
        fail(why + "; the images together give none either (" + e.err +
             "); give the view field with --center X Y --radius R");
    }
    reporter.stage(why + "; the view field of the " + std::to_string(seq.frames()) + " images together: " +
                   fieldText(vf) + " px" + (vf.elliptic ? ", elliptic" : ""));
    return vf;
}

/** The median field of the frames `agree`; its affine of unit determinant, as detectViewField defines it. */
ViewField medianViewField(const std::vector<ViewField>& fields, const std::vector<int>& agree)
{
    std::vector<double> cx, cy, rad, a00, a01, a11;
    for (int k : agree) {
        cx.push_back(fields[k].center.x);
        cy.push_back(fields[k].center.y);
        rad.push_back(fields[k].radius);
        a00.push_back(fields[k].affine(0, 0));
        a01.push_back(fields[k].affine(0, 1));
        a11.push_back(fields[k].affine(1, 1));
    }
    ViewField vf;
    vf.center = Point2d(median(cx), median(cy));
    vf.radius = median(rad);
    Matx22d A(median(a00), median(a01), median(a01), median(a11));
    const double det = determinant(A);
    if (det > 0 && std::isfinite(det))
        A *= 1.0 / std::sqrt(det);
    else
        A = Matx22d::eye();
    vf.affine = A;
    vf.elliptic = norm(A - Matx22d::eye(), NORM_INF) > 0;
    return vf;
}

} // namespace

ViewField commonViewField(const std::vector<std::string>& names, const std::vector<ViewField>& fields,
                          const std::vector<char>& ok, const ViewFieldSequence& seq, const Mat& mask,
                          Reporter& reporter)
{
    std::vector<double> cx, cy, rad;
    for (size_t k = 0; k < names.size(); ++k)
        if (ok[k]) {
            cx.push_back(fields[k].center.x);
            cy.push_back(fields[k].center.y);
            rad.push_back(fields[k].radius);
        }
    // Frames that show too little of the rim give no field; the frames together may show all of it.
    if (2 * cx.size() < names.size())
        return jointViewField(seq, mask, "the view field was found in " + std::to_string(cx.size()) + " of the " +
                                             std::to_string(names.size()) + " images one by one", reporter);

    // One lens took every image: a frame whose field differs from the median by more than 1 % of the radius
    // (at least 1.5 px) is reported and left out of the median.
    const Point2d c0(median(cx), median(cy));
    const double r0 = median(rad);
    const double tol = std::max(1.5, 0.01 * r0);
    std::vector<int> agree;
    for (size_t k = 0; k < names.size(); ++k) {
        if (!ok[k])
            continue;
        const double dc = norm(fields[k].center - c0), dr = std::abs(fields[k].radius - r0);
        if (dc > tol || dr > tol)
            reporter.warn("the view field of '" + names[k] + "' (centre " + fmt("%.1f", fields[k].center.x) + ", " +
                          fmt("%.1f", fields[k].center.y) + ", radius " + fmt("%.1f", fields[k].radius) +
                          ") differs from the median (centre " + fmt("%.1f", c0.x) + ", " + fmt("%.1f", c0.y) +
                          ", radius " + fmt("%.1f", r0) + "); not used for the lens");
        else
            agree.push_back(static_cast<int>(k));
    }
    if (2 * agree.size() < cx.size() || agree.empty())
        fail("the view fields of the images disagree (fewer than half lie within " + fmt("%.1f", tol) +
             " px of the median): are they from one camera? Give the field with --center X Y --radius R");
    const ViewField vf = medianViewField(fields, agree);
    reporter.stage("view field: " + fieldText(vf) + " px (median of " + std::to_string(agree.size()) + " images)" +
                   (vf.elliptic ? ", elliptic" : ""));
    return vf;
}

ViewField givenViewField(const CalibrateImagesParams& params, Size size, const std::string& what, Reporter& reporter)
{
    const Point2d c = params.center;
    if (!(c.x >= 0 && c.x <= size.width && c.y >= 0 && c.y <= size.height))
        fail("--center " + fmt("%g", c.x) + " " + fmt("%g", c.y) + " must lie inside the " + what + " (" +
             std::to_string(size.width) + "x" + std::to_string(size.height) + ")");
    if (params.radius > std::hypot(size.width, size.height))
        fail("--radius " + fmt("%g", params.radius) + " is larger than the " + what + "' diagonal (" +
             fmt("%g", std::hypot(size.width, size.height)) + " px)");
    ViewField vf;
    vf.center = c;
    vf.radius = params.radius;
    reporter.stage("view field given: " + fieldText(vf) + " px");
    return vf;
}

void checkLens(const ViewField& vf, double fov)
{
    try {
        vf.camera(fov).validate();
    } catch (const Exception& e) {
        fail("the view field and --fov do not make a valid lens: " + e.err);
    }
}

SequenceViewField imagesViewField(const std::vector<Frame>& frames, const Mat& mask,
                                  const CalibrateImagesParams& params, Reporter& reporter)
{
    const bool given = params.radius > 0;
    std::vector<char> ok;
    SequenceViewField out;
    out.mask = mask;
    ViewFieldSequence seq;
    // A mask that also zeroes the outside of the view field (a rendered rig's does) would hide the dark border the
    // detection looks for: the field is then detected in the images alone, and the mask restricts the features.
    const bool outside = !given && masksTheOutside(mask);
    if (outside)
        reporter.stage("the mask covers the image border (the outside of the view field): the view field is detected "
                       "without it");
    const Mat fieldMask = outside ? Mat() : mask;
    const std::vector<ViewField> fields =
        readAllImages(frames, !given, params.maxImagePixels, ok, out.size, mask, fieldMask, seq, reporter);
    if (given) {
        out.viewField = givenViewField(params, out.size, "images", reporter);
    } else {
        std::vector<std::string> names;
        for (const Frame& f : frames)
            names.push_back(f.name());
        out.viewField = commonViewField(names, fields, ok, seq, fieldMask, reporter);
    }
    checkLens(out.viewField, params.fov);
    out.usable = usablePixels(mask, seq, reporter);
    return out;
}

Mat usablePixels(const Mat& mask, const ViewFieldSequence& seq, Reporter& reporter)
{
    const Mat still = seq.staticPixels();
    if (still.empty() || countNonZero(still) == 0)
        return mask;
    Mat usable = still == 0;
    if (!mask.empty())
        usable &= mask;
    reporter.stage("static pixels (the camera body, content that does not change over the images): " +
                   fmt("%.1f", 100.0 * countNonZero(still) / still.total()) +
                   " % of the image, left out of the features");
    return usable;
}

} // namespace pipeline
} // namespace omni
} // namespace cv
