#include "app/blob_metadata.h"

#include <cctype>

#include "util/json.h"
#include "util/json_fields.h"
#include "util/status_macros.h"

namespace hydra::tools {
namespace {

constexpr char kDocument[] = "blob metadata";

bool IsSha256(const std::string& s) {
  if (s.size() != 64) return false;
  for (char c : s)
    if (!std::isxdigit(static_cast<unsigned char>(c)) ||
        std::isupper(static_cast<unsigned char>(c)))
      return false;
  return true;
}

Status ParseProvenance(const json::Value& v, Provenance* p) {
  if (!v.is_object()) return json::FieldError("provenance", "must be an object", kDocument);
  json::Fields f(v, "provenance.", kDocument);
  HYDRA_RETURN_IF_ERROR(f.String("exporter", &p->exporter, 64));
  HYDRA_RETURN_IF_ERROR(f.String("family", &p->family, 16));
  if (f.Get("checkpoint") != nullptr) {
    HYDRA_RETURN_IF_ERROR(f.String("checkpoint", &p->checkpoint, 255));
    HYDRA_RETURN_IF_ERROR(f.String("checkpoint_sha256", &p->checkpoint_sha256, 64));
    if (!IsSha256(p->checkpoint_sha256))
      return f.Error("checkpoint_sha256", "must be 64 lower-case hex digits");
  }
  HYDRA_RETURN_IF_ERROR(ReadPrecision(f, kDocument, &p->precision));
  HYDRA_RETURN_IF_ERROR(f.String("date", &p->date, 32));
  return f.NoUnknown();
}

}  // namespace

std::string Provenance::Format() const {
  std::string s = "provenance: family " + family;
  if (!checkpoint.empty())
    s += ", checkpoint " + checkpoint + " (sha256 " + checkpoint_sha256 + ")";
  s += ", " + exporter + ", " + date + ", precision";
  for (const auto& [group, option] : precision) s += " " + group + "=" + option;
  return s + "\n";
}

Status ReadBlobMetadata(const Blob& blob, BlobMetadata* out) {
  *out = BlobMetadata();
  if (blob.metadata_json().empty()) return Status::Ok();
  json::Value root;
  Status s = json::Parse(blob.metadata_json(), &root);
  if (!s.ok()) return Status(StatusCode::kInvalidArgument, "blob metadata: " + s.message());
  if (!root.is_object()) return json::FieldError("(root)", "must be an object", kDocument);
  const json::Value* format = root.Find("format");
  if (format != nullptr && format->is_string() && format->as_string() == "hydra-accuracy") {
    out->has_accuracy = true;  // version 2: the document is the table
    return AccuracyTable::FromValue(root, "", &out->accuracy);
  }
  json::Fields f(root, "", kDocument);
  std::string name;
  HYDRA_RETURN_IF_ERROR(f.String("format", &name));
  if (name != "hydra-metadata")
    return f.Error("format",
                   "is \"" + name + "\", expected \"hydra-metadata\" or \"hydra-accuracy\"");
  if (const json::Value* p = f.Get("provenance")) {
    out->has_provenance = true;
    HYDRA_RETURN_IF_ERROR(ParseProvenance(*p, &out->provenance));
  }
  if (const json::Value* a = f.Get("accuracy")) {
    out->has_accuracy = true;
    HYDRA_RETURN_IF_ERROR(AccuracyTable::FromValue(*a, "accuracy.", &out->accuracy));
  }
  return f.NoUnknown();
}

}  // namespace hydra::tools
