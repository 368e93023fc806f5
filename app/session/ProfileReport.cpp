// writeProfileReport: the profile's report.md, raw CSV and JSON, and gnuplot plots.

#include "app/session/Profile.h"

#include "core/AtomicFile.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iomanip>
#include <sstream>

namespace pcvr::session {
namespace {

std::string fixed(double v, int digits) {
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    if (std::isnan(v)) return "nan";
    std::ostringstream o;
    o << std::fixed << std::setprecision(digits) << v;
    return o.str();
}

std::string percent(double share) {
    return fixed(100.0 * share, 1) + " %";
}

/** A scene name as a file name: letters, digits, '-' and '_' kept, others '_'. */
std::string fileName(const std::string& s) {
    std::string out;
    for (char c : s) out += std::isalnum(static_cast<unsigned char>(c)) || c == '-' ? c : '_';
    return out.empty() ? "scene" : out;
}

Status writeText(const std::filesystem::path& file, const std::string& text) {
    auto f = AtomicFile::create(file);
    if (!f) return f.error();
    PCVR_TRY(f->write(text));
    return f->commit();
}

const ProfileRow* find(const ProfileResult& r, const std::string& scene,
                       const std::string& technique) {
    for (const ProfileRow& row : r.rows)
        if (row.scene == scene && row.technique == technique) return &row;
    return nullptr;
}

std::vector<std::string> techniqueOrder(const ProfileResult& r) {
    std::vector<std::string> names;
    for (const ProfileRow& row : r.rows)
        if (std::find(names.begin(), names.end(), row.technique) == names.end())
            names.push_back(row.technique);
    return names;
}

/** Techniques of scene no other beats in both cost (median ms) and accuracy (SSIM). */
std::vector<std::string> paretoFront(const ProfileResult& r, const std::string& scene) {
    std::vector<const ProfileRow*> rows;
    for (const ProfileRow& row : r.rows)
        if (row.scene == scene) rows.push_back(&row);
    std::vector<std::string> front;
    for (const ProfileRow* a : rows) {
        bool dominated = false;
        for (const ProfileRow* b : rows)
            dominated =
                dominated || (b != a && b->ms.median <= a->ms.median && b->ssim >= a->ssim &&
                              (b->ms.median < a->ms.median || b->ssim > a->ssim));
        if (!dominated) front.push_back(a->technique);
    }
    return front;
}

bool onFront(const std::vector<std::string>& front, const std::string& technique) {
    return std::find(front.begin(), front.end(), technique) != front.end();
}

std::string reportText(const ProfileResult& r) {
    std::ostringstream m;
    const MachineInfo& mc = r.machine;
    const ProfileOptions& o = r.options;
    m << "# pcvr profile\n\n"
      << "- pcvr " << mc.version << "; GL_RENDERER: " << mc.glRenderer << "; CPU: " << mc.cpu
      << " (" << mc.cores << " threads)\n"
      << "- eyes " << mc.eyeSize << " (" << o.resolutionScale << " of the headset's), "
      << (o.quick ? "quick: " : "") << o.frames << " frames per run of which " << o.warmup
      << " warm up and are not counted; fixed point budget; trace: "
      << (o.trace.empty() ? std::string("the bundled look-around") : o.trace.string()) << "\n"
      << "- frame ms: the wall time of a replayed frame, which waits for the GPU (on llvmpipe the "
         "GPU timers see only part of the work, so this is the figure that counts); accuracy: "
         "the left eye against a reference rendering of the same view from every point of the "
         "full-resolution clouds (round splats of 1.5 times the adaptive spacing, with the frame's "
         "shading effects): PSNR (inf: identical), SSIM, and holes (the share of the "
         "reference's covered pixels that show background). Medians over the counted frames.\n\n";

    const std::vector<std::string> techniques = techniqueOrder(r);
    const auto header = [&](const std::string& first) {
        m << "| " << first << " |";
        for (const std::string& s : r.scenes) m << ' ' << s << " |";
        m << "\n|---|";
        for (std::size_t i = 0; i < r.scenes.size(); ++i) m << "---|";
        m << '\n';
    };

    m << "## Time per stereo frame (thesis Table 4.1)\n\n"
         "Median ms, and the change against the default; 95th percentile in brackets.\n\n";
    header("technique");
    for (const std::string& t : techniques) {
        m << "| " << t << " |";
        for (const std::string& s : r.scenes) {
            const ProfileRow* row = find(r, s, t);
            const ProfileRow* base = find(r, s, "default");
            if (!row) {
                m << " not run |";
                continue;
            }
            m << ' ' << fixed(row->ms.median, 1);
            if (base && t != "default" && base->ms.median > 0.0)
                m << " (" << (row->ms.median >= base->ms.median ? "+" : "")
                  << fixed(100.0 * (row->ms.median - base->ms.median) / base->ms.median, 1)
                  << " %)";
            m << " [" << fixed(row->ms.p95, 1) << "] |";
        }
        m << '\n';
    }

    m << "\n## What it buys: accuracy against the reference rendering (thesis Table 4.2, with "
         "accuracy beside cost)\n\n"
         "PSNR dB / SSIM / holes; ★ marks the techniques on the Pareto front of cost (median "
         "ms) against SSIM.\n\n";
    header("technique");
    for (const std::string& t : techniques) {
        m << "| " << t << " |";
        for (const std::string& s : r.scenes) {
            const ProfileRow* row = find(r, s, t);
            if (!row) {
                m << " not run |";
                continue;
            }
            m << ' ' << fixed(row->psnrDb, 2) << " / " << fixed(row->ssim, 4) << " / "
              << percent(row->holes) << (onFront(paretoFront(r, s), t) ? " ★" : "") << " |";
        }
        m << '\n';
    }

    m << "\n## Points and nodes drawn (median per frame, both eyes)\n\n";
    header("technique");
    for (const std::string& t : techniques) {
        m << "| " << t << " |";
        for (const std::string& s : r.scenes) {
            const ProfileRow* row = find(r, s, t);
            m << (row ? std::string(" ") + fixed(row->points, 0) + " points, " +
                            fixed(row->nodes, 0) + " nodes |"
                      : std::string(" not run |"));
        }
        m << '\n';
    }

    m << "\n## Named passes of the default (median GPU timer ms)\n\n";
    std::vector<std::string> passes;
    for (const ProfileRow& row : r.rows)
        for (const auto& [name, spread] : row.passMs)
            if (std::find(passes.begin(), passes.end(), name) == passes.end())
                passes.push_back(name);
    header("pass");
    for (const std::string& p : passes) {
        m << "| " << p << " |";
        for (const std::string& s : r.scenes) {
            // Each pass from the technique that runs it (effects only run in their own rows).
            const ProfileRow* row = find(r, s, "default");
            if (row && !row->passMs.contains(p)) row = nullptr;
            for (const ProfileRow& other : r.rows)
                if (!row && other.scene == s && other.passMs.contains(p)) row = &other;
            m << (row ? std::string(" ") + fixed(row->passMs.at(p).median, 2) +
                            (row->technique == "default" ? std::string()
                                                         : " (" + row->technique + ")") +
                            " |"
                      : std::string(" - |"));
        }
        m << '\n';
    }

    m << "\n## Level of detail: error against budget\n\n";
    if (r.budgets.empty()) {
        m << "No scene draws from a LOD store (plain files are drawn whole), so there is no "
             "budget to sweep.\n";
    } else {
        m << "| scene | budget | points drawn | median ms | PSNR dB | SSIM | holes |\n"
             "|---|---|---|---|---|---|---|\n";
        for (const BudgetRow& b : r.budgets)
            m << "| " << b.scene << " | " << b.budget << " | " << fixed(b.points, 0) << " | "
              << fixed(b.ms.median, 1) << " | " << fixed(b.psnrDb, 2) << " | " << fixed(b.ssim, 4)
              << " | " << percent(b.holes) << " |\n";
    }

    m << "\n## Numerical precision: world coordinates in float against camera-relative doubles\n\n"
         "The first frame of each scene drawn both ways, at the scene's own coordinates and "
         "moved so that its centre is at (1e7, 1e7) m, against the camera-relative frame at its "
         "own coordinates.\n\n"
         "| scene | coordinates | shifted by | pixels off | PSNR dB |\n|---|---|---|---|---|\n";
    for (const PrecisionRow& p : r.precision)
        m << "| " << p.scene << " | " << p.coordinates << " | " << fixed(p.shiftM, 0) << " m | "
          << percent(p.differing) << " | " << fixed(p.psnrDb, 2) << " |\n";

    m << "\n## Plots\n\n";
    for (const std::string& s : r.scenes) {
        const std::string f = fileName(s);
        m << "- `plots/frametime_" << f << ".png`: frame ms of the default over the trace, the "
          << "target and the budget\n"
          << "- `plots/pareto_" << f << ".png`: SSIM against median ms per technique, the "
          << "Pareto front joined\n";
        bool budgets = false;
        for (const BudgetRow& b : r.budgets) budgets = budgets || b.scene == s;
        if (budgets)
            m << "- `plots/budget_" << f << ".png`: PSNR and SSIM against the point budget\n";
    }
    m << "\nRaw numbers: results.csv, passes.csv, frames.csv, budgets.csv, precision.csv, "
         "results.json.\n";
    return m.str();
}

std::string csvResults(const ProfileResult& r) {
    std::ostringstream c;
    c << std::setprecision(17)
      << "scene,technique,group,frames,median_ms,p95_ms,points,nodes,holes,psnr_db,ssim,pareto\n";
    for (const ProfileRow& row : r.rows)
        c << row.scene << ',' << row.technique << ',' << row.group << ',' << row.frames.size()
          << ',' << row.ms.median << ',' << row.ms.p95 << ',' << row.points << ',' << row.nodes
          << ',' << row.holes << ',' << row.psnrDb << ',' << row.ssim << ','
          << (onFront(paretoFront(r, row.scene), row.technique) ? 1 : 0) << '\n';
    return c.str();
}

std::string csvPasses(const ProfileResult& r) {
    std::ostringstream c;
    c << std::setprecision(17) << "scene,technique,pass,median_ms,p95_ms\n";
    for (const ProfileRow& row : r.rows)
        for (const auto& [name, s] : row.passMs)
            c << row.scene << ',' << row.technique << ',' << name << ',' << s.median << ',' << s.p95
              << '\n';
    return c.str();
}

std::string csvFrames(const ProfileResult& r) {
    std::ostringstream c;
    c << std::setprecision(17)
      << "scene,technique,frame,ms,gpu_ms,points,nodes,budget,target_ms,holes,psnr_db,ssim\n";
    for (const ProfileRow& row : r.rows)
        for (const ProfileFrame& f : row.frames)
            c << row.scene << ',' << row.technique << ',' << f.frame << ',' << f.ms << ','
              << f.gpuMs << ',' << f.points << ',' << f.nodes << ',' << f.budget << ','
              << f.targetMs << ',' << f.holes << ',' << f.psnrDb << ',' << f.ssim << '\n';
    return c.str();
}

std::string csvBudgets(const ProfileResult& r) {
    std::ostringstream c;
    c << std::setprecision(17) << "scene,budget,points,median_ms,p95_ms,holes,psnr_db,ssim\n";
    for (const BudgetRow& b : r.budgets)
        c << b.scene << ',' << b.budget << ',' << b.points << ',' << b.ms.median << ',' << b.ms.p95
          << ',' << b.holes << ',' << b.psnrDb << ',' << b.ssim << '\n';
    return c.str();
}

std::string csvPrecision(const ProfileResult& r) {
    std::ostringstream c;
    c << std::setprecision(17) << "scene,coordinates,shift_m,differing,psnr_db\n";
    for (const PrecisionRow& p : r.precision)
        c << p.scene << ',' << p.coordinates << ',' << p.shiftM << ',' << p.differing << ','
          << p.psnrDb << '\n';
    return c.str();
}

/** JSON has no infinity: an infinite PSNR (identical images) is written null. */
nlohmann::json number(double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

std::string jsonResults(const ProfileResult& r) {
    using nlohmann::json;
    json j;
    j["machine"] = {{"gl_renderer", r.machine.glRenderer},
                    {"cpu", r.machine.cpu},
                    {"threads", r.machine.cores},
                    {"pcvr_version", r.machine.version},
                    {"eye_size", r.machine.eyeSize}};
    j["options"] = {{"quick", r.options.quick},
                    {"frames", r.options.frames},
                    {"warmup", r.options.warmup},
                    {"resolution_scale", r.options.resolutionScale},
                    {"trace", r.options.trace.string()}};
    j["scenes"] = r.scenes;
    j["rows"] = json::array();
    for (const ProfileRow& row : r.rows) {
        json passes = json::object();
        for (const auto& [name, s] : row.passMs)
            passes[name] = {{"median_ms", s.median}, {"p95_ms", s.p95}};
        json frames = json::array();
        for (const ProfileFrame& f : row.frames)
            frames.push_back({{"frame", f.frame},
                              {"ms", f.ms},
                              {"gpu_ms", f.gpuMs},
                              {"points", f.points},
                              {"nodes", f.nodes},
                              {"budget", f.budget},
                              {"holes", f.holes},
                              {"psnr_db", number(f.psnrDb)},
                              {"ssim", f.ssim}});
        j["rows"].push_back({{"scene", row.scene},
                             {"technique", row.technique},
                             {"group", row.group},
                             {"median_ms", row.ms.median},
                             {"p95_ms", row.ms.p95},
                             {"points", row.points},
                             {"nodes", row.nodes},
                             {"holes", row.holes},
                             {"psnr_db", number(row.psnrDb)},
                             {"ssim", row.ssim},
                             {"pareto", onFront(paretoFront(r, row.scene), row.technique)},
                             {"passes", passes},
                             {"frames", frames}});
    }
    j["budgets"] = json::array();
    for (const BudgetRow& b : r.budgets)
        j["budgets"].push_back({{"scene", b.scene},
                                {"budget", b.budget},
                                {"points", b.points},
                                {"median_ms", b.ms.median},
                                {"holes", b.holes},
                                {"psnr_db", number(b.psnrDb)},
                                {"ssim", b.ssim}});
    j["precision"] = json::array();
    for (const PrecisionRow& p : r.precision)
        j["precision"].push_back({{"scene", p.scene},
                                  {"coordinates", p.coordinates},
                                  {"shift_m", p.shiftM},
                                  {"differing", p.differing},
                                  {"psnr_db", number(p.psnrDb)}});
    return j.dump(2) + "\n";
}

/** gnuplot's data files and script for every plot; the PNGs it makes are written as .partial
 *  and renamed by the caller once gnuplot succeeded. */
Status writePlots(const ProfileResult& r, const std::filesystem::path& plots,
                  std::vector<std::string>& pngs) {
    std::ostringstream gp;
    gp << "set terminal pngcairo noenhanced size 900,540 font 'sans,10'\nset grid\n"
       << "set key outside right\n";
    const auto quoted = [](const std::filesystem::path& p) {
        std::string q = "'";
        q += p.string();
        q += '\'';
        return q;
    };
    for (const std::string& s : r.scenes) {
        const std::string f = fileName(s);
        const ProfileRow* base = find(r, s, "default");
        if (base && !base->frames.empty()) {
            std::ostringstream d;
            d << std::setprecision(10) << "# frame ms target_ms budget\n";
            std::uint64_t maxBudget = 1;
            for (const ProfileFrame& fr : base->frames) {
                d << fr.frame << ' ' << fr.ms << ' ' << fr.targetMs << ' ' << fr.budget << '\n';
                maxBudget = std::max(maxBudget, fr.budget);
            }
            PCVR_TRY(writeText(plots / ("frametime_" + f + ".dat"), d.str()));
            pngs.push_back("frametime_" + f + ".png");
            gp << "set output " << quoted(plots / ("frametime_" + f + ".png.partial")) << "\n"
               << "set title 'Frame time over the trace: " << s << " (default)'\n"
               << "set xlabel 'frame'\nset ylabel 'ms'\nset y2label 'point budget'\n"
               << "set ytics nomirror\nset y2tics\nset yrange [0:*]\nset y2range [0:"
               << 1.25 * static_cast<double>(maxBudget) << "]\n"
               << "plot " << quoted(plots / ("frametime_" + f + ".dat"))
               << " using 1:2 with linespoints title 'frame ms', '' using 1:3 with lines dt 2 "
                  "title 'target ms', '' using 1:4 axes x1y2 with steps title 'budget'\n"
               << "unset y2tics\nunset y2label\nset ytics mirror\n";
        }
        std::ostringstream d;
        d << std::setprecision(10) << "# ms ssim pareto \"technique\"\n";
        std::vector<const ProfileRow*> front;
        const std::vector<std::string> names = paretoFront(r, s);
        for (const ProfileRow& row : r.rows) {
            if (row.scene != s) continue;
            const bool on = onFront(names, row.technique);
            d << row.ms.median << ' ' << row.ssim << ' ' << (on ? 1 : 0) << " \"" << row.technique
              << "\"\n";
            if (on) front.push_back(&row);
        }
        std::sort(front.begin(), front.end(), [](const ProfileRow* a, const ProfileRow* b) {
            return a->ms.median < b->ms.median;
        });
        d << "\n\n";  // the front, sorted by cost, as a second data block
        for (const ProfileRow* row : front) d << row->ms.median << ' ' << row->ssim << '\n';
        PCVR_TRY(writeText(plots / ("pareto_" + f + ".dat"), d.str()));
        pngs.push_back("pareto_" + f + ".png");
        gp << "set output " << quoted(plots / ("pareto_" + f + ".png.partial")) << "\n"
           << "set title 'Accuracy against cost per technique: " << s << "'\n"
           << "set xlabel 'median ms per stereo frame'\nset ylabel 'SSIM against the reference'\n"
           << "set yrange [*:*]\nset logscale x\n"
           << "plot " << quoted(plots / ("pareto_" + f + ".dat"))
           << " index 0 using 1:2 with points pt 7 title 'technique', '' index 0 using "
              "1:2:4 with labels offset 0.5,0.5 left font ',8' notitle, '' index 1 using 1:2 "
              "with linespoints lw 2 pt 6 ps 2 title 'Pareto front'\n"
           << "unset logscale x\n";
        std::ostringstream b;
        b << std::setprecision(10) << "# budget psnr_db ssim holes\n";
        bool any = false;
        for (const BudgetRow& row : r.budgets) {
            if (row.scene != s) continue;
            any = true;
            b << row.budget << ' ' << (std::isfinite(row.psnrDb) ? row.psnrDb : 100.0) << ' '
              << row.ssim << ' ' << row.holes << '\n';
        }
        if (any) {
            PCVR_TRY(writeText(plots / ("budget_" + f + ".dat"), b.str()));
            pngs.push_back("budget_" + f + ".png");
            gp << "set output " << quoted(plots / ("budget_" + f + ".png.partial")) << "\n"
               << "set title 'Error against point budget: " << s << "'\n"
               << "set xlabel 'point budget'\nset ylabel 'PSNR dB'\nset y2label 'SSIM'\n"
               << "set logscale x\nset ytics nomirror\nset y2tics\nset yrange [*:*]\n"
               << "set y2range [*:*]\nplot " << quoted(plots / ("budget_" + f + ".dat"))
               << " using 1:2 with linespoints title 'PSNR', '' using 1:3 axes x1y2 with "
                  "linespoints title 'SSIM'\n"
               << "unset logscale x\nunset y2tics\nunset y2label\nset ytics mirror\n";
        }
    }
    return writeText(plots / "plots.gp", gp.str());
}

}  // namespace

Status writeProfileReport(const ProfileResult& result, const std::filesystem::path& dir) {
    std::error_code ec;
    const std::filesystem::path plots = dir / "plots";
    std::filesystem::create_directories(plots, ec);
    if (ec) return Error{ErrorKind::Other, plots.string(), "", "cannot create: " + ec.message()};
    PCVR_TRY(writeText(dir / "results.csv", csvResults(result)));
    PCVR_TRY(writeText(dir / "passes.csv", csvPasses(result)));
    PCVR_TRY(writeText(dir / "frames.csv", csvFrames(result)));
    PCVR_TRY(writeText(dir / "budgets.csv", csvBudgets(result)));
    PCVR_TRY(writeText(dir / "precision.csv", csvPrecision(result)));
    PCVR_TRY(writeText(dir / "results.json", jsonResults(result)));
    std::vector<std::string> pngs;
    PCVR_TRY(writePlots(result, plots, pngs));
    const std::string command = "gnuplot '" + (plots / "plots.gp").string() + "' > '" +
                                (plots / "gnuplot.log").string() + "' 2>&1";
    if (std::system(command.c_str()) != 0)
        return Error{ErrorKind::MissingRuntime, (plots / "plots.gp").string(), "gnuplot",
                     "gnuplot failed or is missing (tools/setup.sh installs gnuplot-nox); see " +
                         (plots / "gnuplot.log").string()};
    for (const std::string& png : pngs) {
        std::filesystem::rename(plots / (png + ".partial"), plots / png, ec);
        if (ec)
            return Error{ErrorKind::Other, (plots / png).string(), "", "gnuplot did not make it"};
    }
    // Last: a report.md in DIR means everything it names is there.
    return writeText(dir / "report.md", reportText(result));
}

}  // namespace pcvr::session
