// The option structs next to keyword arguments. A function that takes an options object (robust=, params=,
// bundle=) also keeps keyword arguments for its common fields; the object supplies the values, and a keyword that is
// given with it and differs from its default is refused, since which of the two was meant is not known.
#ifndef CVOMNI_PYTHON_OPTIONS_HPP
#define CVOMNI_PYTHON_OPTIONS_HPP

#include "convert.hpp"

#include "opencv2/omni/bundle_adjustment.hpp"
#include "opencv2/omni/essential.hpp"
#include "opencv2/omni/options.hpp"

#include <optional>
#include <string>

namespace cvomni_py {

/** The options object `object` (a T, or None) of function `fn`, into which keywords are merged by keyword(). */
template <class T>
class OptionsMerge {
public:
    OptionsMerge(const char* fn, const char* objectName, const py::object& object) : fn_(fn), name_(objectName)
    {
        given_ = !object.is_none();
        if (given_) {
            if (!py::isinstance<T>(object))
                throw py::type_error(std::string(fn) + ": " + objectName + " must be a " +
                                     py::str(py::type::of<T>().attr("__name__")).cast<std::string>() + " or None (got " +
                                     py::str(py::type::of(object).attr("__name__")).cast<std::string>() + ")");
            options_ = object.cast<T>();
        }
    }

    /** Without the object, field = value. With it, value must be the keyword's default: the object's field stays. */
    template <class V, class F>
    OptionsMerge& keyword(const char* keywordName, const V& value, const V& defaultValue, F& field, const char* fieldName)
    {
        if (!given_) {
            field = static_cast<F>(value);
        } else if (!(value == defaultValue)) {
            throw py::value_error(std::string(fn_) + ": " + keywordName + "=" + repr(value) + " and " + name_ +
                                  "= were both given: set " + name_ + "." + fieldName + " instead, or leave " +
                                  keywordName + " out");
        }
        return *this;
    }

    T& options() { return options_; }
    bool given() const { return given_; }

private:
    template <class V>
    static std::string repr(const V& v)
    {
        return py::repr(py::cast(v)).template cast<std::string>();
    }
    static std::string repr(const std::optional<double>& v) { return v ? repr(*v) : std::string("None"); }

    const char* fn_;
    const char* name_;
    bool given_ = false;
    T options_;
};

/** The RobustOptions of `fn`: robust (a RobustOptions or None) with the keywords method, prob, threshold (None:
THRESHOLD_AUTO), maxIters and seed, at the defaults `defaults` (threshold: defaultThreshold). */
inline cv::omni::RobustOptions robustOptions(const char* fn, const py::object& robust, int method, double prob,
                                             const std::optional<double>& threshold, int maxIters, uint64_t seed,
                                             const std::optional<double>& defaultThreshold = std::nullopt)
{
    const cv::omni::RobustOptions d;
    OptionsMerge<cv::omni::RobustOptions> m(fn, "robust", robust);
    cv::omni::RobustOptions& o = m.options();
    int methodField = static_cast<int>(o.method);
    std::optional<double> thresholdField = o.threshold;
    m.keyword("method", method, static_cast<int>(d.method), methodField, "method")
        .keyword("prob", prob, d.confidence, o.confidence, "confidence")
        .keyword("threshold", threshold, defaultThreshold, thresholdField, "threshold")
        .keyword("maxIters", maxIters, d.maxIterations, o.maxIterations, "maxIterations")
        .keyword("seed", seed, d.seed, o.seed, "seed");
    o.method = static_cast<cv::omni::OmniEstimationMethod>(methodField);
    o.threshold = thresholdField.value_or(cv::omni::THRESHOLD_AUTO);
    return o;
}

/** params= of a function: an OmniEssentialParams as it is, a RefineOptions as the OmniEssentialParams with that
refinement (the other fields at their defaults); anything else as it is, for OptionsMerge to refuse. */
inline py::object essentialParamsObject(const py::object& params)
{
    if (!params.is_none() && !py::isinstance<cv::omni::OmniEssentialParams>(params) &&
        py::isinstance<cv::omni::RefineOptions>(params))
        return py::cast(cv::omni::OmniEssentialParams(params.cast<cv::omni::RefineOptions>()));
    return params;
}

void register_options(py::module_& m);

} // namespace cvomni_py

#endif
