// cvomni: the C++ half of the accuracy benchmarks (python -m cvomni.bench). It runs what the Python bindings do
// not expose yet on correspondence files and prints JSON: the paper's three sequence approaches
// (calibrateSequence), the bundle adjustment (bundleAdjustSequence), the oracle (findEssentialWithLens with the
// true lens + recoverOmniPose) and feature matching on images (detectViewField + matchFeatures), each timed.
//
//   perf_sequence_accuracy sequence --pairs LIST --camera0 cx,cy,radius,fov [--approaches 1,2,3] [--ba 3]
//                                   [--threshold PX] [--seed K] [--refine 0|1] [--oracle a,b]
//                                   [--ls-fov-tolerance T] [--fov-sigma S] [--out FILE.json]
//   perf_sequence_accuracy match --images LIST --fov DEG --outdir DIR [--max-features N] [--out FILE.json]
//
// LIST (sequence): one pair a line, "i j path" with path a text file of lines "u1 v1 u2 v2 [...]" (pixels;
// further columns ignored, as the renderer's correspondences/*.txt). LIST (match): one image path a line; the
// matches of consecutive images are written to DIR/%06d_%06d.txt and listed in the JSON.
#include "opencv2/omni.hpp"
#include "opencv2/omni/bundle_adjustment.hpp"
#include "opencv2/omni/features.hpp"
#include "opencv2/omni/sequence.hpp"
#include "opencv2/omni/view_field.hpp"

#include <opencv2/imgcodecs.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t0)
{
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::vector<double> parseList(const std::string& s)
{
    std::vector<double> v;
    std::stringstream ss(s);
    std::string item;
    while (std::getline(ss, item, ','))
        if (!item.empty())
            v.push_back(std::stod(item));
    return v;
}

/** A small JSON writer: numbers with 17 significant digits, non-finite numbers as null. */
class Json {
public:
    explicit Json(std::ostream& os) : os_(os) { os_ << std::setprecision(17); }
    void num(double x)
    {
        if (std::isfinite(x))
            os_ << x;
        else
            os_ << "null";
    }
    void key(const char* k) { os_ << '"' << k << "\": "; }
    void str(const std::string& s)
    {
        os_ << '"';
        for (char c : s) {
            if (c == '"' || c == '\\')
                os_ << '\\' << c;
            else if (c == '\n')
                os_ << "\\n";
            else if ((unsigned char)c < 0x20)
                os_ << ' ';
            else
                os_ << c;
        }
        os_ << '"';
    }
    template <int m, int n> void mat(const cv::Matx<double, m, n>& M)
    {
        os_ << '[';
        for (int r = 0; r < m; ++r) {
            if (n > 1)
                os_ << (r ? ", [" : "[");
            else if (r)
                os_ << ", ";
            for (int c = 0; c < n; ++c) {
                if (c)
                    os_ << ", ";
                num(M(r, c));
            }
            if (n > 1)
                os_ << ']';
        }
        os_ << ']';
    }
    void vec(const cv::Vec3d& v) { mat(cv::Matx31d(v[0], v[1], v[2])); }
    std::ostream& raw() { return os_; }

private:
    std::ostream& os_;
};

void writeCamera(Json& j, const cv::omni::OmniCamera& c)
{
    auto& o = j.raw();
    o << "{";
    j.key("a"); j.num(c.a); o << ", ";
    j.key("b"); j.num(c.b); o << ", ";
    j.key("scale"); j.num(c.scale); o << ", ";
    j.key("center"); o << '['; j.num(c.center.x); o << ", "; j.num(c.center.y); o << "], ";
    j.key("radius"); j.num(c.radius); o << ", ";
    j.key("fov_deg"); j.num(c.fov);
    o << "}";
}

void writePoses(Json& j, const std::vector<cv::Matx33d>& R_cw, const std::vector<cv::Vec3d>& t_cw,
                const std::vector<uchar>* posed)
{
    auto& o = j.raw();
    o << '[';
    for (size_t f = 0; f < R_cw.size(); ++f) {
        o << (f ? ",\n    {" : "\n    {");
        j.key("index"); o << f << ", ";
        j.key("posed"); o << (posed ? int((*posed)[f]) : 1) << ", ";
        j.key("R_cw"); j.mat(R_cw[f]); o << ", ";
        j.key("t_cw"); j.vec(t_cw[f]);
        o << '}';
    }
    o << ']';
}

struct PairFile {
    int i = 0, j = 0;
    cv::Mat p1, p2; // N x 2 CV_64F
};

std::vector<PairFile> readPairs(const std::string& list)
{
    std::ifstream in(list);
    if (!in)
        CV_Error(cv::Error::StsBadArg, "perf_sequence_accuracy: cannot read the pair list " + list);
    std::vector<PairFile> pairs;
    std::string line;
    while (std::getline(in, line)) {
        std::stringstream ss(line);
        PairFile p;
        std::string path;
        if (!(ss >> p.i >> p.j >> path))
            continue;
        std::ifstream f(path);
        if (!f)
            CV_Error(cv::Error::StsBadArg, "perf_sequence_accuracy: cannot read " + path);
        std::vector<cv::Point2d> a, b;
        std::string row;
        while (std::getline(f, row)) {
            std::stringstream rs(row);
            double u1, v1, u2, v2;
            if (rs >> u1 >> v1 >> u2 >> v2) {
                a.emplace_back(u1, v1);
                b.emplace_back(u2, v2);
            }
        }
        p.p1 = cv::Mat(a, true).reshape(1);
        p.p2 = cv::Mat(b, true).reshape(1);
        pairs.push_back(p);
    }
    if (pairs.empty())
        CV_Error(cv::Error::StsBadArg, "perf_sequence_accuracy: no pairs in " + list);
    return pairs;
}

std::map<std::string, std::string> parseArgs(int argc, char** argv, int first)
{
    std::map<std::string, std::string> args;
    for (int k = first; k < argc; ++k) {
        std::string a = argv[k];
        if (a.rfind("--", 0) != 0 || k + 1 >= argc)
            CV_Error(cv::Error::StsBadArg, "perf_sequence_accuracy: expected --name value, got " + a);
        args[a.substr(2)] = argv[++k];
    }
    return args;
}

std::string get(const std::map<std::string, std::string>& args, const std::string& k, const std::string& def)
{
    auto it = args.find(k);
    return it == args.end() ? def : it->second;
}

int runSequence(const std::map<std::string, std::string>& args, std::ostream& os)
{
    const std::vector<PairFile> pairs = readPairs(get(args, "pairs", ""));
    const std::vector<double> c0 = parseList(get(args, "camera0", ""));
    CV_Assert(c0.size() == 4 && "--camera0 cx,cy,radius,fov");
    const cv::omni::OmniCamera camera0 = cv::omni::OmniCamera::fromViewField(cv::Point2d(c0[0], c0[1]), c0[2], c0[3]);
    std::vector<double> approaches = parseList(get(args, "approaches", "1,2,3"));
    const int baApproach = std::stoi(get(args, "ba", "0"));
    cv::omni::SequenceParams params;
    params.robust.threshold = std::stod(get(args, "threshold", "1.0"));
    params.robust.seed = std::stoull(get(args, "seed", "0"));
    params.essential.refine = std::stoi(get(args, "refine", "1")) != 0;
    // The least-squares approaches (1) and (2) are very noise sensitive: their estimates often leave
    // findOmniEssential's field-of-view tolerance; --ls-fov-tolerance widens it for them only (0: default).
    const double lsFovTolerance = std::stod(get(args, "ls-fov-tolerance", "0"));

    std::vector<cv::Mat> p1, p2;
    cv::Mat pairFrames((int)pairs.size(), 2, CV_32S);
    for (size_t k = 0; k < pairs.size(); ++k) {
        p1.push_back(pairs[k].p1);
        p2.push_back(pairs[k].p2);
        pairFrames.at<int>((int)k, 0) = pairs[k].i;
        pairFrames.at<int>((int)k, 1) = pairs[k].j;
    }

    Json j(os);
    os << "{\n";
    j.key("approaches");
    os << '[';
    std::map<int, cv::omni::SequenceCalibration> results;
    bool firstApproach = true;
    for (double ad : approaches) {
        const int approach = (int)ad;
        os << (firstApproach ? "\n  {" : ",\n  {");
        firstApproach = false;
        j.key("approach"); os << approach << ", ";
        const auto t0 = Clock::now();
        try {
            cv::omni::SequenceParams ap = params;
            if (approach != cv::omni::SEQUENCE_MEDIAN_RANSAC && lsFovTolerance > 0)
                ap.essential.fovTolerance = lsFovTolerance;
            cv::omni::SequenceCalibration cal =
                cv::omni::calibrateSequence(p1, p2, camera0, cv::omni::SequenceApproach(approach), pairFrames, ap);
            const double secs = secondsSince(t0);
            results[approach] = cal;
            j.key("ok"); os << "true, ";
            j.key("seconds"); j.num(secs); os << ", ";
            j.key("camera"); writeCamera(j, cal.camera); os << ", ";
            j.key("pairs"); os << '[';
            for (size_t k = 0; k < cal.pairs.size(); ++k) {
                const auto& pr = cal.pairs[k];
                os << (k ? ",\n    {" : "\n    {");
                j.key("i"); os << pr.i << ", ";
                j.key("j"); os << pr.j << ", ";
                j.key("valid"); os << (pr.valid ? "true" : "false") << ", ";
                j.key("a"); j.num(pr.a); os << ", ";
                j.key("b"); j.num(pr.b); os << ", ";
                j.key("R"); j.mat(pr.R); os << ", ";
                j.key("t"); j.vec(pr.t); os << ", ";
                j.key("inliers"); os << pr.inliers << ", ";
                j.key("n"); os << p1[k].rows;
                os << '}';
            }
            os << "], ";
            j.key("poses"); writePoses(j, cal.R_cw, cal.t_cw, &cal.posed);
        } catch (const cv::Exception& e) {
            j.key("ok"); os << "false, ";
            j.key("error"); j.str(e.what());
        }
        os << '}';
    }
    os << "]";

    // The bundle adjustment from approach baApproach: from the images only, and with --fov-sigma S > 0 a second
    // one with the field-of-view prior of S degrees (omni_calibrate's default is 1).
    const double fovSigma = std::stod(get(args, "fov-sigma", "0"));
    auto runBundleAdjustment = [&](const char* name, double sigma) {
        os << ",\n";
        j.key(name);
        os << '{';
        auto it = results.find(baApproach);
        if (it == results.end()) {
            j.key("ok"); os << "false, ";
            j.key("error"); j.str("the approach to start from did not run or failed");
            os << '}';
            return;
        }
        const auto t0 = Clock::now();
        try {
            cv::omni::BundleOptions bp;
            bp.threshold = std::max(3.0, 3.0 * params.robust.threshold);
            bp.lossScale = params.robust.threshold;
            bp.fovPrior = camera0.fov;
            bp.fovPriorSigma = sigma;
            cv::omni::BundleAdjustmentResult ba = cv::omni::bundleAdjustSequence(p1, p2, it->second, pairFrames, bp);
            const double secs = secondsSince(t0);
            j.key("ok"); os << "true, ";
            j.key("from_approach"); os << baApproach << ", ";
            j.key("fov_sigma"); j.num(sigma); os << ", ";
            j.key("seconds"); j.num(secs); os << ", ";
            j.key("camera"); writeCamera(j, ba.camera); os << ", ";
            j.key("initial_rms"); j.num(ba.initialRms); os << ", ";
            j.key("final_rms"); j.num(ba.finalRms); os << ", ";
            j.key("inliers"); os << ba.numInliers << ", ";
            j.key("iterations"); os << ba.iterations << ", ";
            j.key("fov_std"); j.num(ba.fovStdDev); os << ", ";
            j.key("ray_angle_std"); j.num(ba.rayAngleStdDev); os << ", ";
            j.key("poses"); writePoses(j, ba.R_cw, ba.t_cw, nullptr);
        } catch (const cv::Exception& e) {
            j.key("ok"); os << "false, ";
            j.key("error"); j.str(e.what());
        }
        os << '}';
    };
    if (baApproach > 0) {
        runBundleAdjustment("bundle_adjustment", 0.0);
        if (fovSigma > 0)
            runBundleAdjustment("bundle_adjustment_fov", fovSigma);
    }

    const std::string oracle = get(args, "oracle", "");
    if (!oracle.empty()) {
        const std::vector<double> ab = parseList(oracle);
        CV_Assert(ab.size() == 2 && "--oracle a,b");
        cv::omni::OmniCamera truth = camera0;
        truth.a = ab[0];
        truth.b = ab[1];
        os << ",\n";
        j.key("oracle");
        os << '[';
        // The pairs of the oracle, to start its bundle adjustment from (the lens fixed to the truth).
        cv::omni::SequenceCalibration oc;
        oc.approach = cv::omni::SEQUENCE_MEDIAN_RANSAC;
        oc.camera = truth;
        oc.camera.fov = 2.0 * truth.theta(truth.radius) * 180.0 / CV_PI;
        int numFrames = 0;
        for (size_t k = 0; k < pairs.size(); ++k) {
            os << (k ? ",\n  {" : "\n  {");
            j.key("i"); os << pairs[k].i << ", ";
            j.key("j"); os << pairs[k].j << ", ";
            const auto t0 = Clock::now();
            try {
                cv::Mat mask;
                cv::omni::RobustOptions pairRobust = params.robust;
                pairRobust.seed += k;
                cv::Mat E = cv::omni::findEssentialWithLens(p1[k], p2[k], truth, pairRobust, mask);
                if (E.empty())
                    CV_Error(cv::Error::StsError, "no essential matrix found");
                cv::Mat R, t;
                const int n = cv::omni::recoverOmniPose(E, p1[k], p2[k], truth, R, t, mask);
                cv::omni::SequencePair sp;
                sp.i = pairs[k].i;
                sp.j = pairs[k].j;
                sp.valid = true;
                sp.a = truth.a;
                sp.b = truth.b;
                sp.E = cv::Matx33d(E);
                sp.R = cv::Matx33d(R);
                sp.t = cv::Vec3d(t);
                sp.mask = mask;
                sp.inliers = n;
                oc.pairs.push_back(sp);
                j.key("ok"); os << "true, ";
                j.key("seconds"); j.num(secondsSince(t0)); os << ", ";
                j.key("R"); j.mat(cv::Matx33d(R)); os << ", ";
                j.key("t"); j.vec(cv::Vec3d(t)); os << ", ";
                j.key("inliers"); os << n;
            } catch (const cv::Exception& e) {
                cv::omni::SequencePair sp;
                sp.i = pairs[k].i;
                sp.j = pairs[k].j;
                sp.mask = cv::Mat::zeros(p1[k].rows, 1, CV_8U);
                oc.pairs.push_back(sp);
                j.key("ok"); os << "false, ";
                j.key("error"); j.str(e.what());
            }
            numFrames = std::max(numFrames, std::max(pairs[k].i, pairs[k].j) + 1);
            os << '}';
        }
        os << ']';
        if (baApproach > 0) {
            // The many-view oracle: the bundle adjustment of poses and points with the true lens held fixed.
            os << ",\n";
            j.key("oracle_bundle_adjustment");
            os << '{';
            const auto t0 = Clock::now();
            try {
                oc.posed = cv::omni::chainRelativePoses(oc.pairs, numFrames, oc.R_cw, oc.t_cw);
                cv::omni::BundleOptions bp;
                bp.threshold = std::max(3.0, 3.0 * params.robust.threshold);
                bp.lossScale = params.robust.threshold;
                bp.refineLens = false;
                cv::omni::BundleAdjustmentResult ba = cv::omni::bundleAdjustSequence(p1, p2, oc, pairFrames, bp);
                j.key("ok"); os << "true, ";
                j.key("seconds"); j.num(secondsSince(t0)); os << ", ";
                j.key("camera"); writeCamera(j, ba.camera); os << ", ";
                j.key("final_rms"); j.num(ba.finalRms); os << ", ";
                j.key("poses"); writePoses(j, ba.R_cw, ba.t_cw, nullptr);
            } catch (const cv::Exception& e) {
                j.key("ok"); os << "false, ";
                j.key("error"); j.str(e.what());
            }
            os << '}';
        }
    }
    os << "\n}\n";
    return 0;
}

int runMatch(const std::map<std::string, std::string>& args, std::ostream& os)
{
    std::ifstream in(get(args, "images", ""));
    if (!in)
        CV_Error(cv::Error::StsBadArg, "perf_sequence_accuracy: cannot read the image list");
    std::vector<std::string> paths;
    std::string line;
    while (std::getline(in, line))
        if (!line.empty())
            paths.push_back(line);
    CV_Assert(paths.size() >= 2 && "match needs at least two images");
    const double fov = std::stod(get(args, "fov", "183"));
    const std::string outdir = get(args, "outdir", ".");
    cv::omni::MatchFeaturesParams mp;
    mp.maxFeatures = std::stoi(get(args, "max-features", "0"));

    Json j(os);
    const auto t0 = Clock::now();
    const cv::Mat first = cv::imread(paths[0], cv::IMREAD_COLOR);
    if (first.empty())
        CV_Error(cv::Error::StsBadArg, "perf_sequence_accuracy: cannot read image " + paths[0]);
    const cv::omni::ViewField vf = cv::omni::detectViewField(first);
    const double vfSecs = secondsSince(t0);
    mp.center = vf.center;
    mp.radius = vf.radius;
    mp.affine = vf.affine;
    os << "{\n";
    j.key("view_field");
    os << '{';
    j.key("center"); os << '['; j.num(vf.center.x); os << ", "; j.num(vf.center.y); os << "], ";
    j.key("radius"); j.num(vf.radius); os << ", ";
    j.key("elliptic"); os << (vf.elliptic ? "true" : "false") << ", ";
    j.key("fov_deg"); j.num(fov); os << ", ";
    j.key("seconds"); j.num(vfSecs);
    os << "},\n";
    j.key("pairs");
    os << '[';
    cv::Mat prev = first;
    for (size_t k = 1; k < paths.size(); ++k) {
        const cv::Mat img = cv::imread(paths[k], cv::IMREAD_COLOR);
        if (img.empty())
            CV_Error(cv::Error::StsBadArg, "perf_sequence_accuracy: cannot read image " + paths[k]);
        const auto t1 = Clock::now();
        cv::Mat a, b;
        const int n = cv::omni::matchFeatures(prev, img, a, b, cv::noArray(), mp);
        const double secs = secondsSince(t1);
        char name[64];
        std::snprintf(name, sizeof(name), "/%06d_%06d.txt", int(k - 1), int(k));
        const std::string path = outdir + name;
        {
            std::ofstream f(path);
            f << std::setprecision(10);
            for (int r = 0; r < n; ++r)
                f << a.at<double>(r, 0) << ' ' << a.at<double>(r, 1) << ' ' << b.at<double>(r, 0) << ' '
                  << b.at<double>(r, 1) << '\n';
            if (!f)
                CV_Error(cv::Error::StsError, "perf_sequence_accuracy: cannot write " + path);
        }
        os << (k > 1 ? ",\n  {" : "\n  {");
        j.key("i"); os << k - 1 << ", ";
        j.key("j"); os << k << ", ";
        j.key("matches"); os << n << ", ";
        j.key("seconds"); j.num(secs); os << ", ";
        j.key("path"); j.str(path);
        os << '}';
        prev = img;
    }
    os << "]\n}\n";
    return 0;
}

} // namespace

int main(int argc, char** argv)
{
    if (argc < 2 || (std::string(argv[1]) != "sequence" && std::string(argv[1]) != "match")) {
        std::cerr << "usage: perf_sequence_accuracy sequence --pairs LIST --camera0 cx,cy,radius,fov "
                     "[--approaches 1,2,3] [--ba 3] [--threshold PX] [--seed K] [--refine 1] [--oracle a,b] "
                     "[--ls-fov-tolerance T] [--fov-sigma S] "
                     "[--out FILE]\n"
                     "       perf_sequence_accuracy match --images LIST --fov DEG --outdir DIR "
                     "[--max-features N] [--out FILE]\n";
        return 2;
    }
    try {
        const auto args = parseArgs(argc, argv, 2);
        std::ostringstream os;
        const int rc = std::string(argv[1]) == "sequence" ? runSequence(args, os) : runMatch(args, os);
        const std::string out = get(args, "out", "");
        if (out.empty()) {
            std::cout << os.str();
        } else {
            const std::string tmp = out + ".tmp";
            {
                std::ofstream f(tmp);
                f << os.str();
                if (!f) {
                    std::cerr << "perf_sequence_accuracy: cannot write " << tmp << "\n";
                    return 1;
                }
            }
            if (std::rename(tmp.c_str(), out.c_str()) != 0) {
                std::cerr << "perf_sequence_accuracy: cannot rename " << tmp << " to " << out << "\n";
                return 1;
            }
        }
        return rc;
    } catch (const std::exception& e) {
        std::cerr << "perf_sequence_accuracy: " << e.what() << "\n";
        return 1;
    }
}
