// The LaTeX format: table.tex and categories.tex (booktabs).
#include "reports/report_formats.h"

#include <functional>
#include <iterator>
#include <set>
#include <sstream>

#include "common/text.h"
#include "reports/metric_text.h"

namespace wiser::reports {

namespace {

// Two-decimal value of a rate as an integer in [0, 100], the precision the
// LaTeX table prints and ranks at; -1 for no data.
int Hundredths(const Rate& r) {
  if (r.n == 0) return -1;
  return static_cast<int>(RoundTo(r.rate * 100, 0));
}

// Wraps `text` in \textbf or \underline when `value` is the best or second
// best of `column` (only with two or more runs holding data).
std::string Highlight(const std::string& text, int value, const std::vector<int>& column) {
  std::set<int, std::greater<int>> distinct;
  int with_data = 0;
  for (const int v : column) {
    if (v >= 0) {
      distinct.insert(v);
      ++with_data;
    }
  }
  if (value < 0 || with_data < 2) return text;
  auto it = distinct.begin();
  if (value == *it) return "\\textbf{" + text + "}";
  if (distinct.size() > 1 && value == *std::next(it)) return "\\underline{" + text + "}";
  return text;
}

std::string TexRate(const Rate& r) { return r.n == 0 ? "--" : Fixed(r.rate, 2); }

std::string TexLabel(const RunSummary& run) {
  return TexEscape(run.label) + (run.provenance.privileged ? " (privileged)" : "");
}

}  // namespace

std::string TexEscape(const std::string& text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&':
      case '%':
      case '$':
      case '#':
      case '_':
      case '{':
      case '}':
        out += '\\';
        out += c;
        break;
      case '~':
        out += "\\textasciitilde{}";
        break;
      case '^':
        out += "\\textasciicircum{}";
        break;
      case '\\':
        out += "\\textbackslash{}";
        break;
      case '<':
        out += "\\textless{}";
        break;
      case '>':
        out += "\\textgreater{}";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::map<std::string, std::string> TexReport(const std::vector<RunSummary>& runs) {
  // Column values for highlighting: [split*3 + metric][run].
  std::vector<std::vector<int>> columns(6);
  for (const RunSummary& run : runs) {
    for (int s = 0; s < 2; ++s) {
      for (int m = 0; m < 3; ++m) {
        columns[s * 3 + m].push_back(Hundredths(MetricRate(run.Split(kSplits[s]), m)));
      }
    }
  }
  std::ostringstream t;
  t << "% WISER results, written by `wiser report --format tex`. Needs \\usepackage{booktabs}.\n"
       "% Grasp / Reach / Success at the final step; errors count as failures. Per column, the\n"
       "% best value across runs is bold and the second best underlined.\n"
       "\\begin{tabular}{lrcccrccc}\n\\toprule\n"
       " & \\multicolumn{4}{c}{Training Set} & \\multicolumn{4}{c}{Test Set} \\\\\n"
       "\\cmidrule(lr){2-5} \\cmidrule(lr){6-9}\n"
       "Method & $n$ & Grasp & Reach & Success & $n$ & Grasp & Reach & Success \\\\\n\\midrule\n";
  for (size_t i = 0; i < runs.size(); ++i) {
    const RunSummary& run = runs[i];
    t << TexLabel(run);
    for (int s = 0; s < 2; ++s) {
      const Counts& c = run.Split(kSplits[s]);
      t << " & " << c.n;
      for (int m = 0; m < 3; ++m) {
        const Rate r = MetricRate(c, m);
        t << " & " << Highlight(TexRate(r), Hundredths(r), columns[s * 3 + m]);
      }
    }
    t << " \\\\\n";
  }
  t << "\\bottomrule\n\\end{tabular}\n";

  // Per-category success, one Train/Test column pair per run.
  std::vector<std::string> categories;
  for (const RunSummary& run : runs) {
    for (const auto& c : run.categories) {
      if (std::find(categories.begin(), categories.end(), c) == categories.end()) {
        categories.push_back(c);
      }
    }
  }
  std::ostringstream c;
  c << "% WISER per-category success, written by `wiser report --format tex`. Needs booktabs.\n"
       "\\begin{tabular}{l";
  for (size_t i = 0; i < runs.size(); ++i) c << "cc";
  c << "}\n\\toprule\n";
  for (size_t i = 0; i < runs.size(); ++i) {
    c << " & \\multicolumn{2}{c}{" << TexLabel(runs[i]) << "}";
  }
  c << " \\\\\n";
  for (size_t i = 0; i < runs.size(); ++i) {
    c << "\\cmidrule(lr){" << 2 + 2 * i << "-" << 3 + 2 * i << "} ";
  }
  c << "\nCategory";
  for (size_t i = 0; i < runs.size(); ++i) c << " & Train & Test";
  c << " \\\\\n\\midrule\n";
  for (const auto& category : categories) {
    c << TexEscape(category);
    for (const RunSummary& run : runs) {
      for (const char* split : kSplits) {
        const auto it = run.by_category.find({split, category});
        c << " & " << (it == run.by_category.end() ? "--" : TexRate(it->second.Success()));
      }
    }
    c << " \\\\\n";
  }
  c << "\\bottomrule\n\\end{tabular}\n";
  return {{"table.tex", t.str()}, {"categories.tex", c.str()}};
}

}  // namespace wiser::reports
