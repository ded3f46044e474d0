#include "spm/pipeline/fields.h"

#include <cmath>

namespace spm::pipeline {

nlohmann::ordered_json FieldToJson(const FieldRef& f) {
  switch (f.kind) {
    case FieldKind::kDouble: return *static_cast<const double*>(f.ptr);
    case FieldKind::kInt: return *static_cast<const int*>(f.ptr);
    case FieldKind::kBool: return *static_cast<const bool*>(f.ptr);
    case FieldKind::kString: return *static_cast<const std::string*>(f.ptr);
    case FieldKind::kDoubleList: return *static_cast<const std::vector<double>*>(f.ptr);
    case FieldKind::kIntList: return *static_cast<const std::vector<int>*>(f.ptr);
    case FieldKind::kStringList: return *static_cast<const std::vector<std::string>*>(f.ptr);
    case FieldKind::kComplexList: {
      nlohmann::ordered_json out = nlohmann::ordered_json::array();
      for (auto z : *static_cast<const std::vector<std::complex<double>>*>(f.ptr)) {
        out.push_back({z.real(), z.imag()});
      }
      return out;
    }
    case FieldKind::kDoublePair: {
      const auto& p = *static_cast<const std::array<double, 2>*>(f.ptr);
      return nlohmann::ordered_json::array({p[0], p[1]});
    }
    case FieldKind::kEnum: return std::string(f.enum_access->get(f.ptr));
    case FieldKind::kOptions: {
      nlohmann::ordered_json out = nlohmann::ordered_json::object();
      for (const auto& child : f.children) out[child.name] = FieldToJson(child);
      return out;
    }
  }
  return nullptr;
}

std::string FieldToTomlValue(const FieldRef& f) {
  if (f.kind == FieldKind::kDouble) {
    const double x = *static_cast<const double*>(f.ptr);
    if (std::isnan(x)) return "nan";
    if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  }
  if (f.kind == FieldKind::kOptions) {
    std::string out = "{ ";
    for (size_t i = 0; i < f.children.size(); ++i) {
      out += (i > 0 ? ", " : "") + f.children[i].name + " = " + FieldToTomlValue(f.children[i]);
    }
    return out + " }";
  }
  return FieldToJson(f).dump();
}

std::string FieldsToToml(const std::string& section, const std::vector<FieldRef>& fields) {
  std::string out = "[" + section + "]\n";
  for (const auto& f : fields) {
    if (f.kind != FieldKind::kOptions) out += f.name + " = " + FieldToTomlValue(f) + "\n";
  }
  for (const auto& f : fields) {
    if (f.kind == FieldKind::kOptions) out += FieldsToToml(section + "." + f.name, f.children);
  }
  return out;
}

}  // namespace spm::pipeline
