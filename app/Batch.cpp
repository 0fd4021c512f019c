#include "app/Batch.h"

#include "app/FileUtil.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>
#include <sstream>

namespace dpslam {
namespace fs = std::filesystem;

namespace {

/// The words of a list value, split at blanks and commas; a double-quoted span is one word
/// with its blanks (a path with spaces, "filter.initial_pose=6 4 0"), the quotes removed.
std::vector<std::string> words(const std::string& s, const std::string& where) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false, any = false;
  for (char ch : s) {
    if (ch == '"') {
      quoted = !quoted;
      any = true;
    } else if (!quoted && (ch == ' ' || ch == '\t' || ch == ',')) {
      if (any) out.push_back(cur);
      cur.clear();
      any = false;
    } else {
      cur += ch;
      any = true;
    }
  }
  if (quoted) throw UserError(where + ": a double quote is not closed");
  if (any) out.push_back(cur);
  return out;
}

const std::vector<std::string> kMethods = {"dpslam", "rbpf"};

std::string formatCount(double n) {
  char b[64];
  std::snprintf(b, sizeof b, n < 1e15 ? "%.0f" : "%.3g", n);
  return b;
}

/// The experiment's [param.NAME] sections: each a list of values for a config key per method.
std::vector<BatchParam> loadParams(Config& cfg, const std::string& path) {
  std::vector<BatchParam> params;
  for (const auto& s : cfg.sections()) {
    if (s.rfind("param.", 0) != 0) continue;
    BatchParam p;
    p.name = s.substr(6);
    if (p.name.empty() || p.name == "seed")
      throw UserError(path + ": [" + s + "]: the name '" + p.name +
                      "' is reserved (seeds go in [batch] seeds)");
    p.values = words(cfg.requireString(s, "values"), cfg.where(s, "values"));
    for (std::size_t i = 0; i < p.values.size(); ++i)
      for (std::size_t j = 0; j < i; ++j)
        if (p.values[i] == p.values[j])
          throw UserError(cfg.where(s, "values") + ": '" + p.values[i] + "' repeated");
    for (const auto& m : kMethods) {
      const std::string k = cfg.getString(s, m, "");
      if (k.empty()) continue;
      const auto dot = k.find('.');
      if (dot == std::string::npos || dot == 0 || dot + 1 == k.size())
        throw UserError(cfg.where(s, m) + ": '" + k + "' is not SECTION.key");
      p.key_for_method[m] = k;
    }
    if (p.key_for_method.empty())
      throw UserError(path + ": [" + s + "] names no config key (dpslam = SECTION.key and/or " +
                      "rbpf = SECTION.key)");
    params.push_back(p);
  }
  return params;
}

}  // namespace

Experiment loadExperiment(const std::string& path) {
  Experiment e;
  e.path = fs::absolute(path).lexically_normal().string();
  Config cfg = Config::fromFile(path);
  const fs::path base = fs::path(e.path).parent_path();
  if (!cfg.hasSection("batch")) throw UserError(path + ": no [batch] section");
  e.out_dir = cfg.getString("batch", "dir", "out/" + fs::path(path).stem().string());
  e.jobs = cfg.getInt("batch", "jobs", 0, 0, 4096);
  e.methods =
      words(cfg.getString("batch", "methods", "dpslam rbpf"), cfg.where("batch", "methods"));
  if (e.methods.empty()) throw UserError(cfg.where("batch", "methods") + ": empty");
  for (const auto& m : e.methods)
    if (std::find(kMethods.begin(), kMethods.end(), m) == kMethods.end())
      throw UserError(cfg.where("batch", "methods") + ": '" + m +
                      "' is not a method (dpslam, rbpf)");
  e.seeds = words(cfg.getString("batch", "seeds", "1"), cfg.where("batch", "seeds"));
  if (e.seeds.empty()) throw UserError(cfg.where("batch", "seeds") + ": empty");
  for (const auto& s : e.seeds) {
    char* end = nullptr;
    const long v = std::strtol(s.c_str(), &end, 10);
    if (*end != '\0' || v < 0)
      throw UserError(cfg.where("batch", "seeds") + ": '" + s + "' is not a non-negative integer");
  }

  std::vector<std::string> dataset_names;
  for (const auto& s : cfg.sections())
    if (s.rfind("dataset.", 0) == 0) dataset_names.push_back(s.substr(8));
  if (cfg.has("batch", "datasets")) {
    const auto listed =
        words(cfg.getString("batch", "datasets", ""), cfg.where("batch", "datasets"));
    for (const auto& d : listed)
      if (std::find(dataset_names.begin(), dataset_names.end(), d) == dataset_names.end())
        throw UserError(cfg.where("batch", "datasets") + ": no [dataset." + d + "] section");
    dataset_names = listed;
  }
  if (dataset_names.empty())
    throw UserError(path + ": no dataset (add a [dataset.NAME] section with config = FILE)");
  // [batch] config and set: the defaults of every dataset (its own config replaces the first,
  // its own set follows the second).
  std::string default_config = cfg.getString("batch", "config", "");
  if (!default_config.empty() && fs::path(default_config).is_relative())
    default_config = (base / default_config).lexically_normal().string();
  const auto setWords = [&](const std::string& sec) {
    std::vector<std::string> out;
    for (const auto& a : words(cfg.getString(sec, "set", ""), cfg.where(sec, "set"))) {
      if (a.find('.') == std::string::npos || a.find('=') == std::string::npos)
        throw UserError(cfg.where(sec, "set") + ": '" + a + "' is not SECTION.key=value");
      out.push_back(a);
    }
    return out;
  };
  const std::vector<std::string> default_set = setWords("batch");
  std::set<std::string> seen;
  for (const auto& d : dataset_names) {
    if (!seen.insert(d).second)
      throw UserError(cfg.where("batch", "datasets") + ": '" + d + "' twice");
    const std::string sec = "dataset." + d;
    BatchDataset ds;
    ds.name = d;
    std::string c;
    if (cfg.has(sec, "config") || default_config.empty()) {
      if (!cfg.has(sec, "config"))
        throw UserError(cfg.where(sec, "config") +
                        ": required key is missing (or set [batch] config for every dataset)");
      c = cfg.requireString(sec, "config");
      if (fs::path(c).is_relative()) c = (base / c).lexically_normal().string();
    } else {
      c = default_config;
    }
    std::error_code ec;  // a name too long for the file system is "no such file", not a throw
    if (!fs::is_regular_file(c, ec))
      throw UserError(
          (cfg.has(sec, "config") ? cfg.where(sec, "config") : cfg.where("batch", "config")) +
          ": " + c + ": no such file");
    ds.config = c;
    ds.overrides = default_set;
    for (const auto& a : setWords(sec)) ds.overrides.push_back(a);
    ds.simulate = cfg.getString(sec, "simulate", "");
    if (cfg.has(sec, "simulate") && ds.simulate.empty())
      throw UserError(cfg.where(sec, "simulate") + ": empty");
    if (!ds.simulate.empty() && fs::path(ds.simulate).is_relative())
      ds.simulate = (base / ds.simulate).lexically_normal().string();
    e.datasets.push_back(ds);
  }

  e.params = loadParams(cfg, path);
  std::sort(e.params.begin(), e.params.end(),
            [](const BatchParam& a, const BatchParam& b) { return a.name < b.name; });
  cfg.requireAllKeysUsed();
  // The product is refused before it is expanded: a few long value lists would otherwise ask
  // for more runs (and memory) than any machine has.
  const double runs = experimentRunCount(e);
  if (runs > static_cast<double>(kMaxBatchRuns))
    throw UserError(path + ": the experiment has " + formatCount(runs) +
                    " runs (datasets x methods x parameter values x seeds); at most " +
                    std::to_string(kMaxBatchRuns) + " are allowed");
  return e;
}

double experimentRunCount(const Experiment& e) {
  double total = 0;
  for (const auto& m : e.methods) {
    double per = static_cast<double>(e.seeds.size());
    for (const auto& p : e.params)
      if (p.key_for_method.count(m)) per *= static_cast<double>(p.values.size());
    total += per;
  }
  return total * static_cast<double>(e.datasets.size());
}

std::string runId(const std::string& dataset, const std::string& method,
                  const std::vector<std::pair<std::string, std::string>>& params,
                  const std::string& seed) {
  std::string id = dataset + "__" + method;
  for (const auto& [k, v] : params)
    if (!v.empty()) id += "__" + k + "=" + v;
  id += "__seed=" + seed;
  for (char& ch : id)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '.' || ch == '_' || ch == '-' ||
          ch == '='))
      ch = '_';
  return id;
}

std::vector<BatchRun> expandRuns(const Experiment& e) {
  std::vector<BatchRun> runs;
  for (const auto& d : e.datasets)
    for (const auto& m : e.methods) {
      // The parameters that apply to this method, as an odometer over their values.
      std::vector<const BatchParam*> ps;
      for (const auto& p : e.params)
        if (p.key_for_method.count(m)) ps.push_back(&p);
      std::vector<std::size_t> idx(ps.size(), 0);
      for (;;) {
        for (const auto& seed : e.seeds) {
          BatchRun r;
          r.dataset = d.name;
          r.method = m;
          r.seed = seed;
          r.overrides = d.overrides;
          for (const auto& p : e.params) {
            const auto it = std::find(ps.begin(), ps.end(), &p);
            if (it == ps.end()) {
              r.params.push_back({p.name, ""});
              continue;
            }
            const std::string& v = p.values[idx[static_cast<std::size_t>(it - ps.begin())]];
            r.params.push_back({p.name, v});
            r.overrides.push_back(p.key_for_method.at(m) + "=" + v);
          }
          r.overrides.push_back("filter.seed=" + seed);
          r.overrides.push_back("rbpf.seed=" + seed);
          // One thread per run: runs go in parallel instead, and both methods are timed alike
          // (MRPT's RBPF is single-threaded; DP-SLAM's results do not depend on threads).
          r.overrides.push_back("filter.threads=1");
          r.id = runId(r.dataset, r.method, r.params, r.seed);
          runs.push_back(std::move(r));
        }
        std::size_t k = 0;
        while (k < ps.size() && ++idx[k] == ps[k]->values.size()) idx[k++] = 0;
        if (k == ps.size()) break;
      }
    }
  std::set<std::string> ids;
  for (const auto& r : runs)
    if (!ids.insert(r.id).second)
      throw UserError(e.path + ": two runs would share the id '" + r.id +
                      "' (a parameter value repeated?)");
  return runs;
}

RunState runState(const std::string& run_dir) {
  const fs::path res = fs::path(run_dir) / "result.json";
  std::error_code ec;
  if (!fs::is_regular_file(res, ec)) return RunState::NotDone;
  try {
    const Json j = Json::parse(readFileMaybeGz(res.string()), res.string());
    const Json* st = j.find("status");
    if (!st || st->type() != Json::Type::String) return RunState::NotDone;
    if (st->asString() == "failed") return RunState::Failed;
    if (st->asString() != "ok") return RunState::NotDone;
    const fs::path sum = fs::path(run_dir) / "summary.json";
    if (!fs::is_regular_file(sum, ec)) return RunState::NotDone;
    const Json s = Json::parse(readFileMaybeGz(sum.string()), sum.string());
    const Json* c = s.find("completed");
    return c && c->type() == Json::Type::Bool && c->asBool() ? RunState::Finished
                                                             : RunState::NotDone;
  } catch (const UserError&) {
    return RunState::NotDone;  // unreadable or truncated: not to be trusted
  }
}

const std::vector<std::string>& resultColumns() {
  static const std::vector<std::string> c = {
      "primary_error_m", "ate_rmse_m", "ate_mean_m", "rpe_trans_rmse_m", "rel_trans_mean_m",
      "rel_rot_mean_deg", "final_error_m", "final_error_deg", "map_agreement", "process_wall_s",
      "filter_wall_s", "cpu_s", "time_per_step_s", "peak_rss_mb", "peak_vmhwm_mb", "steps",
      "particles", "resolution_m",
      // against dead reckoning (the log's odometry from the same start) and the world's map
      "ate_aligned_rmse_m", "odometry_ate_rmse_m", "odometry_ate_aligned_rmse_m", "ate_ratio",
      "ate_aligned_ratio", "odometry_final_error_m", "map_precision", "map_recall",
      "map_wall_recovery", "map_free_outside"};
  return c;
}

Json toJson(const ResultRow& r) {
  Json j = Json::object();
  j.set("run_id", r.run_id)
      .set("dataset", r.dataset)
      .set("method", r.method)
      .set("seed", r.seed)
      .set("status", r.status)
      .set("error", r.error)
      .set("finished_at", r.finished_at);
  Json p = Json::object();
  for (const auto& [k, v] : r.params) p.set(k, v);
  j.set("params", p);
  Json v = Json::object();
  for (const auto& c : resultColumns()) {
    const auto it = r.values.find(c);
    v.set(c, it == r.values.end() ? Json() : Json(it->second));
  }
  j.set("values", v);
  return j;
}

ResultRow resultFromJson(const Json& j, const std::string& origin) {
  ResultRow r;
  try {
    const auto str = [&](const char* k) {
      const Json* v = j.find(k);
      if (!v) throw std::logic_error(std::string("no '") + k + "'");
      return v->asString();
    };
    r.run_id = str("run_id");
    r.dataset = str("dataset");
    r.method = str("method");
    r.seed = str("seed");
    r.status = str("status");
    r.error = str("error");
    r.finished_at = str("finished_at");
    const Json* p = j.find("params");
    if (!p || !p->isObject()) throw std::logic_error("no 'params' object");
    for (std::size_t i = 0; i < p->size(); ++i)
      r.params.push_back({p->keyAt(i), p->at(i).asString()});
    const Json* v = j.find("values");
    if (!v || !v->isObject()) throw std::logic_error("no 'values' object");
    for (std::size_t i = 0; i < v->size(); ++i) r.values[v->keyAt(i)] = v->at(i).asDouble();
  } catch (const std::logic_error& e) {
    throw UserError(origin + ": not a dpslam batch result (" + e.what() + ")");
  }
  return r;
}

namespace {

std::string paramKey(const ResultRow& r) {
  std::string k;
  for (const auto& [n, v] : r.params) k += n + "=" + v + ";";
  return k;
}

// Numeric-aware ordering of parameter values (50 < 200 < 1000).
bool valueLess(const std::string& a, const std::string& b) {
  char *ea = nullptr, *eb = nullptr;
  const double x = std::strtod(a.c_str(), &ea), y = std::strtod(b.c_str(), &eb);
  const bool na = !a.empty() && *ea == '\0', nb = !b.empty() && *eb == '\0';
  if (na && nb && x != y) return x < y;
  if (na != nb) return na;
  return a < b;
}

bool rowLess(const ResultRow& a, const ResultRow& b) {
  if (a.dataset != b.dataset) return a.dataset < b.dataset;
  if (a.method != b.method) return a.method < b.method;
  for (std::size_t i = 0; i < std::min(a.params.size(), b.params.size()); ++i) {
    if (a.params[i].first != b.params[i].first) return a.params[i].first < b.params[i].first;
    if (a.params[i].second != b.params[i].second)
      return valueLess(a.params[i].second, b.params[i].second);
  }
  if (a.params.size() != b.params.size()) return a.params.size() < b.params.size();
  if (a.seed != b.seed) return valueLess(a.seed, b.seed);
  return a.run_id < b.run_id;
}

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string o = "\"";
  for (char c : s) o += c == '"' ? std::string("\"\"") : std::string(1, c);
  return o + "\"";
}

std::string csvNumber(double v) {
  return std::isfinite(v) ? Json::number(v) : std::string();
}

std::vector<std::vector<std::string>> parseCsv(const std::string& t, const std::string& origin) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> row;
  std::string f;
  bool quoted = false, any = false;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const char c = t[i];
    if (quoted) {
      if (c == '"') {
        if (i + 1 < t.size() && t[i + 1] == '"') {
          f += '"';
          ++i;
        } else {
          quoted = false;
        }
      } else {
        f += c;
      }
    } else if (c == '"') {
      quoted = true;
      any = true;
    } else if (c == ',') {
      row.push_back(f);
      f.clear();
      any = true;
    } else if (c == '\n' || c == '\r') {
      if (c == '\r' && i + 1 < t.size() && t[i + 1] == '\n') ++i;
      if (any || !f.empty()) {
        row.push_back(f);
        rows.push_back(row);
      }
      row.clear();
      f.clear();
      any = false;
    } else {
      f += c;
      any = true;
    }
  }
  if (quoted) throw UserError(origin + ": unterminated quoted field");
  if (any || !f.empty()) {
    row.push_back(f);
    rows.push_back(row);
  }
  return rows;
}

}  // namespace

std::vector<ResultRow> mergeResults(const std::vector<ResultRow>& rows) {
  std::map<std::string, ResultRow> by_id;
  for (const auto& r : rows) {
    auto it = by_id.find(r.run_id);
    if (it == by_id.end()) {
      by_id.emplace(r.run_id, r);
      continue;
    }
    const ResultRow& old = it->second;
    const bool r_ok = r.status == "ok", old_ok = old.status == "ok";
    if ((r_ok && !old_ok) || (r_ok == old_ok && r.finished_at > old.finished_at)) it->second = r;
  }
  std::vector<ResultRow> out;
  for (auto& [id, r] : by_id) out.push_back(r);
  std::sort(out.begin(), out.end(), rowLess);
  return out;
}

std::string resultsCsv(const std::vector<ResultRow>& rows) {
  std::set<std::string> names;
  for (const auto& r : rows)
    for (const auto& [k, v] : r.params) names.insert(k);
  std::ostringstream os;
  os << "run_id,dataset,method";
  for (const auto& n : names) os << "," << csvField("param_" + n);
  os << ",seed,status,error";
  for (const auto& c : resultColumns()) os << "," << c;
  os << ",finished_at\n";
  for (const auto& r : rows) {
    os << csvField(r.run_id) << "," << csvField(r.dataset) << "," << csvField(r.method);
    for (const auto& n : names) {
      std::string v;
      for (const auto& [k, val] : r.params)
        if (k == n) v = val;
      os << "," << csvField(v);
    }
    os << "," << csvField(r.seed) << "," << csvField(r.status) << "," << csvField(r.error);
    for (const auto& c : resultColumns()) {
      const auto it = r.values.find(c);
      os << "," << (it == r.values.end() ? std::string() : csvNumber(it->second));
    }
    os << "," << csvField(r.finished_at) << "\n";
  }
  return os.str();
}

std::vector<ResultRow> parseResultsCsv(const std::string& text, const std::string& origin) {
  const auto rows = parseCsv(text, origin);
  if (rows.empty()) throw UserError(origin + ": empty CSV");
  const auto& h = rows[0];
  const auto col = [&](const std::string& n) -> std::size_t {
    const auto it = std::find(h.begin(), h.end(), n);
    if (it == h.end())
      throw UserError(origin + ": no column '" + n + "' (not a dpslam results.csv)");
    return static_cast<std::size_t>(it - h.begin());
  };
  const std::size_t c_id = col("run_id"), c_ds = col("dataset"), c_m = col("method"),
                    c_seed = col("seed"), c_st = col("status"), c_err = col("error"),
                    c_fin = col("finished_at");
  std::vector<ResultRow> out;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const auto& r = rows[i];
    if (r.size() != h.size())
      throw UserError(origin + ": row " + std::to_string(i + 1) + " has " +
                      std::to_string(r.size()) + " fields, the header " + std::to_string(h.size()));
    ResultRow x;
    x.run_id = r[c_id];
    x.dataset = r[c_ds];
    x.method = r[c_m];
    x.seed = r[c_seed];
    x.status = r[c_st];
    x.error = r[c_err];
    x.finished_at = r[c_fin];
    for (std::size_t k = 0; k < h.size(); ++k)
      if (h[k].rfind("param_", 0) == 0) x.params.push_back({h[k].substr(6), r[k]});
    for (const auto& c : resultColumns()) {
      const auto it = std::find(h.begin(), h.end(), c);
      if (it == h.end()) continue;
      const std::string& v = r[static_cast<std::size_t>(it - h.begin())];
      if (v.empty()) {
        x.values[c] = std::nan("");
        continue;
      }
      char* end = nullptr;
      const double d = std::strtod(v.c_str(), &end);
      if (*end != '\0')
        throw UserError(origin + ": row " + std::to_string(i + 1) + ", " + c + ": '" + v +
                        "' is not a number");
      x.values[c] = d;
    }
    out.push_back(std::move(x));
  }
  return out;
}

MeanStdN meanStd(const std::vector<double>& values) {
  MeanStdN m;
  double sum = 0;
  for (double v : values)
    if (std::isfinite(v)) {
      sum += v;
      ++m.n;
    }
  if (m.n == 0) {
    m.mean = m.std = std::nan("");
    return m;
  }
  m.mean = sum / static_cast<double>(m.n);
  if (m.n < 2) {
    m.std = std::nan("");
    return m;
  }
  double ss = 0;
  for (double v : values)
    if (std::isfinite(v)) ss += (v - m.mean) * (v - m.mean);
  m.std = std::sqrt(ss / static_cast<double>(m.n - 1));
  return m;
}

std::vector<ConfigSummary> summarize(const std::vector<ResultRow>& rows_in) {
  std::vector<ResultRow> rows = rows_in;
  std::sort(rows.begin(), rows.end(), rowLess);
  std::vector<ConfigSummary> out;
  std::vector<std::vector<const ResultRow*>> members;
  for (const auto& r : rows) {
    ConfigSummary* s = nullptr;
    for (std::size_t i = 0; i < out.size(); ++i)
      if (out[i].dataset == r.dataset && out[i].method == r.method &&
          paramKey(*members[i].front()) == paramKey(r)) {
        s = &out[i];
        members[i].push_back(&r);
      }
    if (!s) {
      ConfigSummary c;
      c.dataset = r.dataset;
      c.method = r.method;
      c.params = r.params;
      out.push_back(c);
      members.push_back({&r});
    }
  }
  for (std::size_t i = 0; i < out.size(); ++i) {
    for (const ResultRow* r : members[i]) {
      ++out[i].runs;
      if (r->status != "ok") ++out[i].failed;
    }
    for (const auto& c : resultColumns()) {
      std::vector<double> v;
      for (const ResultRow* r : members[i]) {
        if (r->status != "ok") continue;
        const auto it = r->values.find(c);
        if (it != r->values.end()) v.push_back(it->second);
      }
      out[i].stats[c] = meanStd(v);
    }
  }
  return out;
}

std::string formatMeanStd(const MeanStdN& m, const char* fmt) {
  if (m.n == 0 || !std::isfinite(m.mean)) return "n/a";
  char a[64], b[64];
  std::snprintf(a, sizeof a, fmt, m.mean);
  if (m.n < 2 || !std::isfinite(m.std)) return a;
  std::snprintf(b, sizeof b, fmt, m.std);
  return std::string(a) + " ± " + b;
}

std::string shellQuote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                        "0123456789_-./=:+,@%") == std::string::npos)
    return s;
  std::string o = "'";
  for (char c : s) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return o + "'";
}

MeanWorst meanWorst(const std::vector<const ResultRow*>& rows, const std::string& column,
                    bool higher_is_better) {
  MeanWorst m;
  double sum = 0;
  for (const ResultRow* r : rows) {
    if (r->status != "ok") continue;
    const auto it = r->values.find(column);
    if (it == r->values.end() || !std::isfinite(it->second)) continue;
    const double v = it->second;
    sum += v;
    if (m.n++ == 0 || (higher_is_better ? v < m.worst : v > m.worst)) {
      m.worst = v;
      m.worst_dataset = r->dataset;
      m.worst_seed = r->seed;
    }
  }
  if (m.n) m.mean = sum / static_cast<double>(m.n);
  return m;
}

const std::vector<SuiteMetric>& suiteMetrics() {
  static const std::vector<SuiteMetric> m = {
      {"ate_ratio", "ATE / dead reckoning", false},
      {"ate_aligned_ratio", "aligned ATE / dead reckoning", false},
      {"ate_rmse_m", "ATE RMSE [m]", false},
      {"ate_aligned_rmse_m", "aligned ATE RMSE [m]", false},
      {"final_error_m", "final error [m]", false},
      {"map_precision", "occupied precision", true},
      {"map_recall", "occupied recall", true},
      {"map_wall_recovery", "walls at 1 cell", true},
      {"map_free_outside", "free outside walls", false},
  };
  return m;
}

namespace {

SuiteEntry suiteEntry(const std::vector<const ResultRow*>& rows) {
  SuiteEntry e;
  e.dataset = rows.front()->dataset;
  e.method = rows.front()->method;
  e.params = rows.front()->params;
  e.runs = rows.size();
  e.beats_odometry_every_seed = true;
  for (const ResultRow* r : rows) {
    const bool ok = r->status == "ok";
    e.ok += ok;
    const auto it = r->values.find("ate_ratio");
    if (!ok || it == r->values.end() || !(it->second < 1)) e.beats_odometry_every_seed = false;
  }
  for (const auto& m : suiteMetrics())
    e.stats[m.column] = meanWorst(rows, m.column, m.higher_is_better);
  return e;
}

Json toJson(const SuiteEntry& e, bool overall) {
  Json j = Json::object();
  if (!overall) j.set("dataset", e.dataset);
  j.set("method", e.method);
  Json p = Json::object();
  for (const auto& [k, v] : e.params)
    if (!v.empty()) p.set(k, v);
  j.set("params", p).set("runs", e.runs).set("ok", e.ok);
  if (overall)
    j.set("datasets", e.datasets).set("datasets_beating_odometry", e.datasets_beating_odometry);
  else
    j.set("beats_odometry_every_seed", e.beats_odometry_every_seed);
  Json ms = Json::object();
  for (const auto& m : suiteMetrics()) {
    const MeanWorst& w = e.stats.at(m.column);
    Json x = Json::object();
    x.set("mean", std::isfinite(w.mean) ? Json(w.mean) : Json())
        .set("worst", std::isfinite(w.worst) ? Json(w.worst) : Json())
        .set("n", w.n);
    if (w.n) {
      if (overall) x.set("worst_dataset", w.worst_dataset);
      x.set("worst_seed", w.worst_seed);
    }
    ms.set(m.column, x);
  }
  j.set("metrics", ms);
  return j;
}

}  // namespace

SuiteSummary summarizeSuite(const std::vector<ResultRow>& rows_in) {
  std::vector<ResultRow> rows = rows_in;
  std::sort(rows.begin(), rows.end(), rowLess);
  SuiteSummary s;
  // Groups in row order: (dataset, method, parameters), and (method, parameters).
  std::vector<std::vector<const ResultRow*>> per, all;
  for (const auto& r : rows) {
    const auto find = [&](std::vector<std::vector<const ResultRow*>>& groups, bool by_dataset) {
      for (auto& g : groups)
        if ((!by_dataset || g.front()->dataset == r.dataset) && g.front()->method == r.method &&
            paramKey(*g.front()) == paramKey(r)) {
          g.push_back(&r);
          return;
        }
      groups.push_back({&r});
    };
    find(per, true);
    find(all, false);
  }
  for (const auto& g : per) s.per_dataset.push_back(suiteEntry(g));
  for (const auto& g : all) {
    SuiteEntry e = suiteEntry(g);
    e.dataset.clear();
    e.beats_odometry_every_seed = false;
    for (const auto& d : s.per_dataset)
      if (d.method == e.method && d.params == e.params) {
        ++e.datasets;
        e.datasets_beating_odometry += d.beats_odometry_every_seed;
      }
    s.overall.push_back(e);
  }
  return s;
}

Json toJson(const SuiteSummary& s) {
  Json per = Json::array(), all = Json::array();
  for (const auto& e : s.per_dataset) per.push(toJson(e, false));
  for (const auto& e : s.overall) all.push(toJson(e, true));
  Json j = Json::object();
  j.set("per_dataset", per).set("overall", all);
  return j;
}

}  // namespace dpslam
