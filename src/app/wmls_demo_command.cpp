// `mfsoil wmls-demo`: the one-dimensional example of Sect. 4.2. The five points and values of the paper
// are fitted by WMLS about each of 200 equally spaced x in [0.5, 3.8] (the weight centred at x), and the
// fit's value and first and second derivatives at x are written as CSV (x,value,d1,d2); optionally a
// figure like the paper's Fig. 3 (degrees 2 and 3, several h).
#include <fmt/format.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/commands.hpp"
#include "io/atomic_file.hpp"
#include "io/svg_plot.hpp"
#include "wmls/stencil.hpp"

namespace mfsoil::app {
namespace {

using wmls::DifferentialOperator;

// Sect. 4.2: Gamma and f.
const std::vector<Eigen::Vector3d> example_points{{0.5, 0, 0}, {1.6, 0, 0}, {2.4, 0, 0}, {3.2, 0, 0}, {3.8, 0, 0}};
const std::vector<double> example_values{-0.6, 0.0, -0.2, 2.0, 3.4};
constexpr int samples = 200;
constexpr double x_first = 0.5, x_last = 3.8;

struct Curve {
  std::vector<double> x, value, d1, d2;
};

// The moving fit: at each x a stencil centred at x over all five points. Derivatives above the degree
// are those of the fit, i.e. zero. option: the option h came from, for the message when it is too small.
Curve moving_fit(int degree, double h, const wmls::Weight& weight, const char* option = "--h") {
  std::vector<DifferentialOperator> ops{DifferentialOperator::value()};
  if (degree >= 1) ops.push_back(DifferentialOperator::first(0));
  if (degree >= 2) ops.push_back(DifferentialOperator::second(0, 0));
  wmls::StencilBuilder builder(wmls::MonomialBasis(1, degree), ops, {weight});
  const std::vector<wmls::PointIndex> all{0, 1, 2, 3, 4};
  Curve c;
  wmls::Stencil s;
  for (int i = 0; i < samples; ++i) {
    const double x = x_first + (x_last - x_first) * i / (samples - 1);
    try {
      builder.build(example_points, Eigen::Vector3d(x, 0, 0), -1, all, h, s);
    } catch (const wmls::StencilError& e) {
      // Whose fault: too few points within h (h too small), too few of them with a weight that counts
      // (gamma so large that the weights vanish but at the centre), or neither (h so large that the
      // points coincide at the scale of h).
      const auto count = [&](bool weighted) {
        return std::count_if(example_points.begin(), example_points.end(), [&](const Eigen::Vector3d& p) {
          const double r = std::abs(p[0] - x);
          return r < h && (!weighted || weight(r, h) > 1e-12 * weight(0.0, h));
        });
      };
      const auto inside = count(false), weighted = count(true);
      if (inside <= degree)
        throw std::invalid_argument(fmt::format("{} {:g} is too small for degree {}: {}", option, h, degree, e.what()));
      if (weighted <= degree)
        throw std::invalid_argument(fmt::format("--gamma {:g} is too large for {} {:g}: only {} of the {} points within h "
                                                "keep a weight above 1e-12 of the centre's: {}",
                                                weight.gamma, option, h, weighted, inside, e.what()));
      throw std::invalid_argument(fmt::format("{} {:g} gives no fit of degree {}: {}", option, h, degree, e.what()));
    }
    c.x.push_back(x);
    c.value.push_back(s.apply(0, example_values));
    c.d1.push_back(degree >= 1 ? s.apply(1, example_values) : 0.0);
    c.d2.push_back(degree >= 2 ? s.apply(2, example_values) : 0.0);
  }
  return c;
}

// Like the paper's Fig. 3: (a) degree 2 on the left, (b) degree 3 on the right; the continuous
// approximations for every h on top with the five data points, the weight functions w(r, h) of those h
// below them (the supports that make the difference), then the first and second derivatives of the fits.
plot::Figure fig3(const wmls::Weight& weight, const std::vector<double>& hs) {
  plot::Figure fig;
  fig.title = fmt::format("WMLS, Sect. 4.2 (Fig. 3): five points, {} weight, gamma = {:g}", wmls::name(weight.kind),
                          weight.gamma);
  fig.columns = 2;
  const std::vector<int> degrees{2, 3};
  std::vector<plot::Panel> value, support, d1, d2;
  for (int degree : degrees) {
    const std::string tag = degree == 2 ? "(a) degree 2" : "(b) degree 3";
    value.push_back({fmt::format("{}: approximation", tag), "x", "f~(x)", false, false, {}});
    support.push_back({fmt::format("{}: weight", tag), "r = |x_i - x|", "w(r, h)", false, false, {}});
    d1.push_back({fmt::format("{}: first derivative", tag), "x", "f~'(x)", false, false, {}});
    d2.push_back({fmt::format("{}: second derivative", tag), "x", "f~''(x)", false, false, {}});
    const std::size_t col = value.size() - 1;
    for (double h : hs) {
      const Curve c = moving_fit(degree, h, weight, "--figure-h");
      const std::string label = fmt::format("h = {:g}", h);
      value[col].series.push_back({label, c.x, c.value});
      d1[col].series.push_back({label, c.x, c.d1});
      d2[col].series.push_back({label, c.x, c.d2});
      plot::Series w{label, {}, {}};
      const double r_max = 1.05 * *std::max_element(hs.begin(), hs.end());
      for (int i = 0; i <= samples; ++i) {
        const double r = r_max * i / samples;
        w.x.push_back(r);
        w.y.push_back(weight(r, h));
      }
      support[col].series.push_back(w);
    }
    plot::Series data{"data", {}, example_values, false, true, false};
    for (const auto& p : example_points) data.x.push_back(p[0]);
    value[col].series.push_back(data);  // last, so the curves keep the same colours in every panel
  }
  for (const auto* row : {&value, &support, &d1, &d2}) {
    for (const plot::Panel& panel : *row) fig.panels.push_back(panel);
  }
  return fig;
}

}  // namespace

void add_wmls_demo_command(CLI::App& app) {
  struct Options {
    int degree = 2;
    double h = 3.0;
    std::string out, figure, weight = "gaussian";
    double gamma = 6.0;
    std::vector<double> figure_h{3.0, 4.0, 6.0, 10.0};
  };
  auto opt = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("wmls-demo", "the 1D WMLS example of Sect. 4.2 (value, d1, d2 on 200 points)");
  cmd->add_option("--degree", opt->degree, "degree of the monomial basis (>= 0; at most 4 for the 5 points)")
      ->capture_default_str();
  cmd->add_option("--h", opt->h, "smoothing length h of the weight (4.3), > 0")->capture_default_str();
  cmd->add_option("--out", opt->out, "CSV file to write: x,value,d1,d2")->required();
  cmd->add_option("--weight", opt->weight, "weight: gaussian (our reading of (4.3)), exponential, wendland")
      ->capture_default_str();
  cmd->add_option("--gamma", opt->gamma, "decay rate gamma of the exponential weights")->capture_default_str();
  cmd->add_option("--figure", opt->figure,
                  "also write an SVG figure like Fig. 3: degrees 2 and 3, the fits, weights and derivatives for "
                  "every --figure-h");
  cmd->add_option("--figure-h", opt->figure_h, "smoothing lengths drawn in the figure, comma separated")
      ->delimiter(',')
      ->capture_default_str();
  cmd->callback([opt] {
    const int basis_size = opt->degree + 1;
    if (opt->degree < 0) throw std::invalid_argument(fmt::format("--degree must be >= 0, got {}", opt->degree));
    if (!(opt->h > 0.0 && std::isfinite(opt->h)))
      throw std::invalid_argument(fmt::format("--h must be a finite number > 0, got {:g}", opt->h));
    if (basis_size > static_cast<int>(example_points.size())) {
      throw std::invalid_argument(fmt::format("--degree {} needs at least {} points; the example has {}", opt->degree,
                                              basis_size, example_points.size()));
    }
    if (!(opt->gamma > 0.0 && std::isfinite(opt->gamma)))
      throw std::invalid_argument(fmt::format("--gamma must be a finite number > 0, got {:g}", opt->gamma));
    if (opt->figure_h.empty()) throw std::invalid_argument("--figure-h needs at least one smoothing length");
    for (double h : opt->figure_h) {
      if (!(h > 0.0 && std::isfinite(h)))
        throw std::invalid_argument(fmt::format("--figure-h values must be finite numbers > 0, got {:g}", h));
    }
    const wmls::Weight weight{wmls::weight_kind_from_name(opt->weight), opt->gamma};
    // Everything is computed before any file is opened, so bad input leaves nothing behind.
    const Curve c = moving_fit(opt->degree, opt->h, weight);
    std::optional<plot::Figure> figure;
    if (!opt->figure.empty()) figure = fig3(weight, opt->figure_h);
    io::AtomicFile csv(opt->out);
    csv.stream() << "x,value,d1,d2\n";
    for (std::size_t i = 0; i < c.x.size(); ++i) {
      csv.stream() << fmt::format("{:.17g},{:.17g},{:.17g},{:.17g}\n", c.x[i], c.value[i], c.d1[i], c.d2[i]);
    }
    if (figure) plot::write_svg(*figure, opt->figure);
    csv.commit();
  });
}

}  // namespace mfsoil::app
