#include "app/accuracy_table.h"

#include <cstdio>

#include "util/json.h"
#include "util/json_fields.h"
#include "util/status_macros.h"

namespace hydra::tools {
namespace {

constexpr char kDocument[] = "accuracy table";

// An object of named values; `read` parses one member's value.
template <typename Read>
Status Members(json::Fields& f, const std::string& key, Read read) {
  const json::Value* v = f.Get(key);
  if (v == nullptr) return f.Error(key, "is missing");
  if (!v->is_object()) return f.Error(key, "must be an object");
  for (const auto& m : v->members()) HYDRA_RETURN_IF_ERROR(read(f.Name(key) + "." + m.first, m));
  return Status::Ok();
}

Status NonNegative(const std::string& where, const json::Value& v, double* out) {
  if (!v.is_number() || !(v.as_number() >= 0))
    return json::FieldError(where, "must be a non-negative number", kDocument);
  *out = v.as_number();
  return Status::Ok();
}

Status ParseDecision(const std::string& where, const json::Value& v, AccuracyTable::Decision* d) {
  if (!v.is_object()) return json::FieldError(where, "must be an object", kDocument);
  json::Fields f(v, where + ".", kDocument);
  HYDRA_RETURN_IF_ERROR(f.Int("ticks", 0, 100000000, &d->ticks));
  HYDRA_RETURN_IF_ERROR(f.Int("kept", 0, d->ticks, &d->kept));
  HYDRA_RETURN_IF_ERROR(
      f.Number("smallest_reference_margin", 0, 1e30, &d->smallest_reference_margin));
  HYDRA_RETURN_IF_ERROR(f.Int("smallest_margin_tick", 0, d->ticks, &d->smallest_margin_tick));
  HYDRA_RETURN_IF_ERROR(f.Number("smallest_headroom", 0, 1e30, &d->smallest_headroom));
  if (f.Get("decoupled_headroom") != nullptr) {
    HYDRA_RETURN_IF_ERROR(f.Number("decoupled_headroom", 0, 1e30, &d->decoupled_headroom));
    HYDRA_RETURN_IF_ERROR(f.Number("largest_lead_error", 0, 1e30, &d->largest_lead_error));
  }
  return f.NoUnknown();
}

Status ParseErrors(json::Fields& f, const std::string& key,
                   std::vector<std::pair<std::string, double>>* list) {
  return Members(f, key, [&](const std::string& where, const auto& m) {
    double v = 0;
    const Status number = NonNegative(where, m.second, &v);
    if (number.ok()) list->emplace_back(m.first, v);
    return number;
  });
}

Status ParseDecisions(json::Fields& f, std::vector<AccuracyTable::Decision>* list) {
  return Members(f, "decisions", [&](const std::string& where, const auto& m) {
    AccuracyTable::Decision d;
    d.name = m.first;
    const Status parsed = ParseDecision(where, m.second, &d);
    if (parsed.ok()) list->push_back(d);
    return parsed;
  });
}

Status ParseHeldOut(const json::Value& v, const std::string& prefix, AccuracyTable::HeldOut* h) {
  if (!v.is_object())
    return json::FieldError(prefix.substr(0, prefix.size() - 1), "must be an object", kDocument);
  json::Fields f(v, prefix, kDocument);
  HYDRA_RETURN_IF_ERROR(f.Int("ticks", 1, 100000000, &h->ticks));
  const json::Value* episodes = f.Get("episodes");
  if (episodes == nullptr || !episodes->is_array() || episodes->items().empty())
    return f.Error("episodes", "must be a non-empty list of episode names");
  for (const json::Value& e : episodes->items()) {
    if (!e.is_string() || e.as_string().empty() || e.as_string().size() > 255)
      return f.Error("episodes", "must be a non-empty list of episode names");
    h->episodes.push_back(e.as_string());
  }
  HYDRA_RETURN_IF_ERROR(ParseErrors(f, "max_abs_error", &h->max_abs_error));
  HYDRA_RETURN_IF_ERROR(ParseDecisions(f, &h->decisions));
  return f.NoUnknown();
}

std::string FormatDecision(const AccuracyTable::Decision& d, double safety,
                           double decoupled_safety) {
  char line[320];
  std::snprintf(line, sizeof line,
                "%-12s kept on %d/%d ticks, smallest reference margin %.3g (tick %d), "
                "headroom %.3g (needs %.3g)",
                d.name.c_str(), d.kept, d.ticks, d.smallest_reference_margin,
                d.smallest_margin_tick, d.smallest_headroom, safety);
  std::string s = line;
  if (d.decoupled_headroom >= 0) {
    std::snprintf(line, sizeof line, ", decoupled %.3g (needs %.3g; largest lead error %.3g)",
                  d.decoupled_headroom, decoupled_safety, d.largest_lead_error);
    s += line;
  }
  return s;
}

}  // namespace

Status ReadPrecision(json::Fields& f, const std::string& document,
                     std::vector<std::pair<std::string, std::string>>* out) {
  return Members(f, "precision", [&](const std::string& where, const auto& m) {
    if (!m.second.is_string() || m.second.as_string().empty() || m.second.as_string().size() > 16)
      return json::FieldError(where, "must be a precision name (1..16 characters)", document);
    out->emplace_back(m.first, m.second.as_string());
    return Status::Ok();
  });
}

Status AccuracyTable::FromJson(std::string_view text, AccuracyTable* out) {
  json::Value root;
  Status s = json::Parse(text, &root);
  if (!s.ok()) return Status(StatusCode::kInvalidArgument, "accuracy table: " + s.message());
  return FromValue(root, "", out);
}

Status AccuracyTable::FromValue(const json::Value& root, const std::string& prefix,
                                AccuracyTable* out) {
  if (!root.is_object())
    return json::FieldError(prefix.empty() ? "(root)" : prefix.substr(0, prefix.size() - 1),
                            "must be an object", kDocument);
  AccuracyTable t;
  json::Fields f(root, prefix, kDocument);
  std::string format;
  HYDRA_RETURN_IF_ERROR(f.String("format", &format));
  if (format != "hydra-accuracy")
    return f.Error("format", "is \"" + format + "\", expected \"hydra-accuracy\"");
  HYDRA_RETURN_IF_ERROR(f.String("episode", &t.episode, 255));
  HYDRA_RETURN_IF_ERROR(f.Int("ticks", 1, 100000000, &t.ticks));
  HYDRA_RETURN_IF_ERROR(f.Number("safety", 1, 1e6, &t.safety));
  if (f.Get("decoupled_safety") != nullptr)
    HYDRA_RETURN_IF_ERROR(f.Number("decoupled_safety", 0, 1e6, &t.decoupled_safety));
  HYDRA_RETURN_IF_ERROR(f.Int("candidates", 1, 1000000, &t.candidates));
  HYDRA_RETURN_IF_ERROR(ReadPrecision(f, kDocument, &t.precision));
  HYDRA_RETURN_IF_ERROR(ParseErrors(f, "max_abs_error", &t.max_abs_error));
  HYDRA_RETURN_IF_ERROR(ParseErrors(f, "bounds", &t.bounds));
  HYDRA_RETURN_IF_ERROR(ParseDecisions(f, &t.decisions));
  if (const json::Value* held = f.Get("held_out"))
    HYDRA_RETURN_IF_ERROR(ParseHeldOut(*held, f.Name("held_out."), &t.held_out));
  const json::Value* tick = f.Get("tick_ms");
  if (tick == nullptr || !tick->is_object()) return f.Error("tick_ms", "must be an object");
  json::Fields tf(*tick, f.Name("tick_ms."), kDocument);
  HYDRA_RETURN_IF_ERROR(tf.Number("blob", 0, 1e9, &t.tick_ms));
  HYDRA_RETURN_IF_ERROR(tf.Number("f32", 0, 1e9, &t.f32_tick_ms));
  if (tf.Get("threads") != nullptr) HYDRA_RETURN_IF_ERROR(tf.Int("threads", 1, 64, &t.threads));
  HYDRA_RETURN_IF_ERROR(tf.NoUnknown());
  HYDRA_RETURN_IF_ERROR(f.NoUnknown());
  *out = std::move(t);
  return Status::Ok();
}

std::string AccuracyTable::Format() const {
  std::string s = "accuracy table (exporter gate, episode " + episode + ", " +
                  std::to_string(ticks) + " ticks, " + std::to_string(candidates) +
                  " candidates):\n  precision:";
  for (const auto& [group, p] : precision) s += " " + group + "=" + p;
  char line[256];
  for (const auto& [name, err] : max_abs_error) {
    std::string bound = "-";
    for (const auto& [b, v] : bounds)
      if (b == name) {
        std::snprintf(line, sizeof line, "%.1e", v);
        bound = line;
      }
    std::snprintf(line, sizeof line, "\n  %-12s max abs error %10.3e  bound %s", name.c_str(), err,
                  bound.c_str());
    s += line;
  }
  for (const Decision& d : decisions) s += "\n  " + FormatDecision(d, safety, decoupled_safety);
  if (held_out.ticks > 0) {
    std::string names;
    for (const std::string& e : held_out.episodes) names += (names.empty() ? "" : ", ") + e;
    s += "\n  held out of the search: " + std::to_string(held_out.ticks) + " ticks of " + names +
         ":";
    for (const auto& [name, err] : held_out.max_abs_error) {
      std::snprintf(line, sizeof line, "\n    %-12s max abs error %10.3e", name.c_str(), err);
      s += line;
    }
    for (const Decision& d : held_out.decisions)
      s += "\n    " + FormatDecision(d, safety, decoupled_safety);
  }
  std::snprintf(line, sizeof line,
                "\n  tick %.2f ms vs fp32 %.2f ms (measured at export, %d thread%s)\n", tick_ms,
                f32_tick_ms, threads, threads == 1 ? "" : "s");
  return s + line;
}

}  // namespace hydra::tools
