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
    // Nodes: one per (pair, match, side).
    std::vector<int> nodeFrame;
    std::vector<Point2d> nodePix;
    std::vector<std::pair<int, int>> links;
    for (int k = 0; k < numPairs; ++k) {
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
            const int a = static_cast<int>(nodeFrame.size());
            nodeFrame.push_back(frames[k][0]);
            nodePix.emplace_back(P1[k].at<double>(n, 0), P1[k].at<double>(n, 1));
            nodeFrame.push_back(frames[k][1]);
            nodePix.emplace_back(P2[k].at<double>(n, 0), P2[k].at<double>(n, 1));
            links.emplace_back(a, a + 1);
        }
    }
    const int N = static_cast<int>(nodeFrame.size());
    DisjointSets sets(N);
    for (const auto& l : links)
        sets.unite(l.first, l.second);
    // One frame's observations that agree within tolerance are one point: sweep in (frame, u) order.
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
    // Components -> tracks: one observation per frame, or the track is inconsistent and dropped.
    std::map<int, std::vector<int>> comp;
    for (int i = 0; i < N; ++i)
        comp[sets.find(i)].push_back(i);
    std::vector<int> outFrame, outTrack;
    std::vector<Point2d> outPix;
    int numTracks = 0;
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
            outFrame.push_back(fp.first);
            outTrack.push_back(numTracks);
            outPix.push_back(fp.second);
        }
        ++numTracks;
    }
    const int K = static_cast<int>(outFrame.size());
    if (frameIds.needed())
        Mat(K, 1, CV_32S, outFrame.data()).copyTo(frameIds);
    if (trackIds.needed())
        Mat(K, 1, CV_32S, outTrack.data()).copyTo(trackIds);
    if (pixels.needed())
        Mat(K, 2, CV_64F, reinterpret_cast<double*>(outPix.data())).copyTo(pixels);
    return numTracks;
}

} // namespace omni
} // namespace cv
