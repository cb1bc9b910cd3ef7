// The registry of lens models, for users: their names and parameter names (lens/lens_models.hpp).
#include "opencv2/omni/lens.hpp"

#include "lens/lens_models.hpp"

namespace cv {
namespace omni {

std::vector<std::string> lensModelNames()
{
    return {lens::DivisionLens::kName, lens::EquidistantLens::kName, lens::KannalaBrandtLens::kName,
            lens::DoubleSphereLens::kName, lens::EucmLens::kName, lens::MeiLens::kName, lens::OcamLens::kName,
            lens::RadialPolyLens::kName};
}

std::vector<std::string> lensModelParamNames(const std::string& model)
{
    lens::ModelId id;
    if (!lens::modelIdOf(model, id))
        CV_Error(Error::StsBadArg, format("unknown lens model '%s'", model.c_str()));
    return lens::visitModel(id, [](auto m) {
        using M = decltype(m);
        const int n = M::kNumParams >= 0 ? M::kNumParams : 6;
        return std::vector<std::string>(M::paramNames(), M::paramNames() + n);
    });
}

} // namespace omni
} // namespace cv
