// Reading the fields of the JSON camera files (cvomni, basalt, woodscape) with errors that name the file and the
// key (a.b[0].c) instead of nlohmann's own exceptions.
#ifndef OPENCV_OMNI_IO_JSON_FIELDS_HPP
#define OPENCV_OMNI_IO_JSON_FIELDS_HPP

#include "camera_format.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <string>
#include <vector>

namespace cv {
namespace omni {
namespace io {

using Json = nlohmann::ordered_json;

inline Json parseJson(const std::string& text, const std::string& path)
{
    try {
        return Json::parse(text);
    } catch (const nlohmann::json::exception& e) {
        fileError(path, "", std::string("not valid JSON (") + e.what() + ")");
    }
}

/** True when text is a JSON object with the member key at its top level. */
inline bool jsonHasMember(const std::string& text, const char* key)
{
    if (!startsWith(text, '{'))
        return false;
    try {
        const Json j = Json::parse(text);
        return j.is_object() && j.contains(key);
    } catch (const nlohmann::json::exception&) {
        return false;
    }
}

inline const Json& member(const Json& obj, const std::string& key, const std::string& where, const std::string& path)
{
    const std::string keyPath = where.empty() ? key : where + "." + key;
    if (!obj.is_object())
        fileError(path, where, "is not an object");
    auto it = obj.find(key);
    if (it == obj.end())
        fileError(path, keyPath, "missing");
    return *it;
}

inline double number(const Json& j, const std::string& keyPath, const std::string& path)
{
    if (!j.is_number())
        fileError(path, keyPath, "is not a number (" + j.dump() + ")");
    const double x = j.get<double>();
    if (!std::isfinite(x))
        fileError(path, keyPath, "is not finite");
    return x;
}

inline double numberAt(const Json& obj, const std::string& key, const std::string& where, const std::string& path)
{
    return number(member(obj, key, where, path), where.empty() ? key : where + "." + key, path);
}

/** An image size: a non-negative integer, possibly written as a real number (WoodScape writes 1280.0). */
inline int imageSize(const Json& j, const std::string& keyPath, const std::string& path)
{
    const double x = number(j, keyPath, path);
    if (x < 0 || x > 1e6 || x != std::floor(x))
        fileError(path, keyPath, "is not an image size in pixels (" + j.dump() + ")");
    return static_cast<int>(x);
}

inline std::vector<double> numbers(const Json& j, const std::string& keyPath, const std::string& path, int n = -1)
{
    if (!j.is_array())
        fileError(path, keyPath, "is not an array");
    if (n >= 0 && static_cast<int>(j.size()) != n)
        fileError(path, keyPath, "needs " + std::to_string(n) + " numbers, got " + std::to_string(j.size()));
    std::vector<double> v;
    for (size_t i = 0; i < j.size(); ++i)
        v.push_back(number(j[i], keyPath + "[" + std::to_string(i) + "]", path));
    return v;
}

inline std::string text(const Json& j, const std::string& keyPath, const std::string& path)
{
    if (!j.is_string())
        fileError(path, keyPath, "is not a string");
    return j.get<std::string>();
}

} // namespace io
} // namespace omni
} // namespace cv

#endif
