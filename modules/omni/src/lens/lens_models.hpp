// The registry of the lens models: one type per model (lens/*.hpp), and the dispatch from a model's name.
#ifndef OMNI_SRC_LENS_LENS_MODELS_HPP
#define OMNI_SRC_LENS_LENS_MODELS_HPP

#include "division.hpp"
#include "double_sphere.hpp"
#include "kannala_brandt.hpp"
#include "mei.hpp"
#include "ocam.hpp"
#include "radial_poly.hpp"

#include <opencv2/core.hpp>

#include <string>
#include <utility>

namespace cv {
namespace omni {
namespace lens {

enum class ModelId { Division, Equidistant, KannalaBrandt, DoubleSphere, Eucm, Mei, Ocam, RadialPoly };

constexpr int kModelCount = 8;

/** The model of a name ("division", "kb", ...); false for an unknown name. */
inline bool modelIdOf(const std::string& name, ModelId& id)
{
    static const std::pair<const char*, ModelId> names[kModelCount] = {
        {DivisionLens::kName, ModelId::Division},          {EquidistantLens::kName, ModelId::Equidistant},
        {KannalaBrandtLens::kName, ModelId::KannalaBrandt}, {DoubleSphereLens::kName, ModelId::DoubleSphere},
        {EucmLens::kName, ModelId::Eucm},                  {MeiLens::kName, ModelId::Mei},
        {OcamLens::kName, ModelId::Ocam},                  {RadialPolyLens::kName, ModelId::RadialPoly}};
    for (const auto& n : names)
        if (name == n.first) {
            id = n.second;
            return true;
        }
    return false;
}

/** f(Model{}) for the model id: the one switch over the models. */
template <class F>
decltype(auto) visitModel(ModelId id, F&& f)
{
    switch (id) {
    case ModelId::Division: return f(DivisionLens{});
    case ModelId::Equidistant: return f(EquidistantLens{});
    case ModelId::KannalaBrandt: return f(KannalaBrandtLens{});
    case ModelId::DoubleSphere: return f(DoubleSphereLens{});
    case ModelId::Eucm: return f(EucmLens{});
    case ModelId::Mei: return f(MeiLens{});
    case ModelId::Ocam: return f(OcamLens{});
    case ModelId::RadialPoly: break;
    }
    return f(RadialPolyLens{});
}

/** The parameter check of a model with n values: "" when they are a lens's. */
template <class M>
std::string checkModelParams(M, const double* p, int n)
{
    if (M::kNumParams >= 0 && n != M::kNumParams)
        return std::string("the ") + M::kName + " lens takes " + std::to_string(M::kNumParams) + " parameters (" +
               [] {
                   std::string s;
                   for (int k = 0; k < M::kNumParams; ++k)
                       s += (k ? ", " : "") + std::string(M::paramNames()[k]);
                   return s;
               }() +
               "), got " + std::to_string(n);
    return M::checkParams(p);
}
inline std::string checkModelParams(OcamLens, const double* p, int n) { return OcamLens::checkParams(p, n); }

} // namespace lens
} // namespace omni
} // namespace cv

#endif
