// Tracks: the observations of one scene point in many views, from pairwise matches by union-find on (view, pixel)
// (buildTracks, opencv2/omni/bundle_adjustment.hpp).
#include "opencv2/omni/bundle_adjustment.hpp"

#include "../sequence_input.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

namespace cv {
namespace omni {

namespace {

/** Union-find with path halving. */
struct DisjointSets {
    explicit DisjointSets(int n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
    int find(int x)
    {
        while (parent[x] != x)
            x = parent[x] = parent[parent[x]];
        return x;
    }
    void unite(int x, int y)
    {
        x = find(x);
        y = find(y);
        if (x != y)
            parent[std::max(x, y)] = std::min(x, y);
    }
    std::vector<int> parent;
};

/** The masks, one per pair (none when masks is empty). */
std::vector<Mat> pairMasks(InputArrayOfArrays masks, int numPairs)
{
    std::vector<Mat> M;
    if (!masks.empty()) {
        if (masks.kind() != _InputArray::STD_VECTOR_MAT && masks.kind() != _InputArray::STD_VECTOR_VECTOR &&
            masks.kind() != _InputArray::STD_ARRAY_MAT)
            CV_Error(Error::StsBadArg, "masks must be a list of arrays, one per pair");
        masks.getMatVector(M);
        if (static_cast<int>(M.size()) != numPairs)
            CV_Error(Error::StsUnmatchedSizes,
                     format("masks has %d arrays but there are %d pairs", static_cast<int>(M.size()), numPairs));
    }
    return M;
}

/** Nodes: one per (pair, match, side), each match a link between its two. */
struct TrackNodes {
    std::vector<int> frame;
    std::vector<Point2d> pix;
    std::vector<std::pair<int, int>> links;
};

TrackNodes matchNodes(const std::vector<Mat>& P1, const std::vector<Mat>& P2, const std::vector<Vec2i>& frames,
                      const std::vector<Mat>& M)
{
    TrackNodes nodes;
    for (int k = 0; k < static_cast<int>(P1.size()); ++k) {
        Mat mk;
        if (!M.empty() && !M[k].empty()) {
            if (static_cast<int>(M[k].total()) != P1[k].rows)
                CV_Error(Error::StsUnmatchedSizes, format("masks[%d] has %d entries but pair %d has %d matches", k,
                                                          static_cast<int>(M[k].total()), k, P1[k].rows));
            M[k].reshape(1, static_cast<int>(M[k].total())).convertTo(mk, CV_8U);
        }
        for (int n = 0; n < P1[k].rows; ++n) {
            if (!mk.empty() && !mk.at<uchar>(n))
                continue;
            const int a = static_cast<int>(nodes.frame.size());
            nodes.frame.push_back(frames[k][0]);
            nodes.pix.emplace_back(P1[k].at<double>(n, 0), P1[k].at<double>(n, 1));
            nodes.frame.push_back(frames[k][1]);
            nodes.pix.emplace_back(P2[k].at<double>(n, 0), P2[k].at<double>(n, 1));
            nodes.links.emplace_back(a, a + 1);
        }
    }
    return nodes;
}

/** One frame's observations that agree within tolerance are one point: sweep in (frame, u) order. */
void uniteCoincidentNodes(const TrackNodes& nodes, double tolerance, DisjointSets& sets)
{
    const std::vector<int>& nodeFrame = nodes.frame;
    const std::vector<Point2d>& nodePix = nodes.pix;
    const int N = static_cast<int>(nodeFrame.size());
    std::vector<int> order(N);
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int x, int y) {
        return nodeFrame[x] != nodeFrame[y] ? nodeFrame[x] < nodeFrame[y] : nodePix[x].x < nodePix[y].x;
    });
    for (int i = 0; i < N; ++i)
        for (int j = i + 1; j < N; ++j) {
            const int x = order[i], y = order[j];
            if (nodeFrame[y] != nodeFrame[x] || nodePix[y].x - nodePix[x].x > tolerance)
                break;
            if (std::abs(nodePix[y].y - nodePix[x].y) <= tolerance)
                sets.unite(x, y);
        }
}

/** The tracks' observations: frame, track and pixel of each. */
struct TrackTable {
    std::vector<int> frame, track;
    std::vector<Point2d> pix;
    int numTracks = 0;
};

/** Components -> tracks: one observation per frame, or the track is inconsistent and dropped. */
TrackTable consistentTracks(const TrackNodes& nodes, double tolerance, DisjointSets& sets)
{
    const std::vector<int>& nodeFrame = nodes.frame;
    const std::vector<Point2d>& nodePix = nodes.pix;
    const int N = static_cast<int>(nodeFrame.size());
    std::map<int, std::vector<int>> comp;
    for (int i = 0; i < N; ++i)
        comp[sets.find(i)].push_back(i);
    TrackTable out;
    for (auto& c : comp) {
        std::map<int, Point2d> perFrame;
        bool consistent = true;
        for (int i : c.second) {
            auto it = perFrame.find(nodeFrame[i]);
            if (it == perFrame.end())
                perFrame.emplace(nodeFrame[i], nodePix[i]);
            else if (std::abs(it->second.x - nodePix[i].x) > tolerance ||
                     std::abs(it->second.y - nodePix[i].y) > tolerance)
                consistent = false;
        }
        if (!consistent || perFrame.size() < 2)
            continue;
        for (const auto& fp : perFrame) {
            out.frame.push_back(fp.first);
            out.track.push_back(out.numTracks);
            out.pix.push_back(fp.second);
        }
        ++out.numTracks;
    }
    return out;
}

} // namespace

int buildTracks(InputArrayOfArrays points1, InputArrayOfArrays points2, InputArray pairFrames,
                InputArrayOfArrays masks, OutputArray frameIds, OutputArray trackIds, OutputArray pixels,
                double tolerance)
{
    std::vector<Mat> P1, P2;
    detail::toPointListPairs(points1, points2, P1, P2);
    if (!(tolerance >= 0 && std::isfinite(tolerance)))
        CV_Error(Error::StsOutOfRange, format("tolerance must be >= 0 (got %g)", tolerance));
    const int numPairs = static_cast<int>(P1.size());
    const std::vector<Vec2i> frames = detail::pairFrameIndices(pairFrames, numPairs);
    const std::vector<Mat> M = pairMasks(masks, numPairs);
    const TrackNodes nodes = matchNodes(P1, P2, frames, M);
    DisjointSets sets(static_cast<int>(nodes.frame.size()));
    for (const auto& l : nodes.links)
        sets.unite(l.first, l.second);
    uniteCoincidentNodes(nodes, tolerance, sets);
    TrackTable out = consistentTracks(nodes, tolerance, sets);
    const int K = static_cast<int>(out.frame.size());
    if (frameIds.needed())
        Mat(K, 1, CV_32S, out.frame.data()).copyTo(frameIds);
    if (trackIds.needed())
        Mat(K, 1, CV_32S, out.track.data()).copyTo(trackIds);
    if (pixels.needed())
        Mat(K, 2, CV_64F, reinterpret_cast<double*>(out.pix.data())).copyTo(pixels);
    return out.numTracks;
}

} // namespace omni
} // namespace cv
