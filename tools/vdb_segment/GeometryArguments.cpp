#include "GeometryArguments.h"

#include "CliSupport.h"

namespace vdbseg::cli {

GeometryOptions GeometryArguments::resolve() const
{
    GeometryOptions options = geometry;
    options.neighborhoods.adaptive = neighborhood == "adaptive";
    options.curvature.method = parseCurvatureMethod(method);
    options.smooth = smooth > 0.f;
    if (options.smooth) options.smoothing.sigma = smooth;
    options.normals.keepInputNormals = !ignoreInputNormals;
    options.normals.outward = !keepNormalSigns;
    return options;
}

std::string GeometryArguments::describe() const
{
    return "method " + method + ", " + std::to_string(resolveDirectionCount(resolve().curvature)) +
           " directions, " + neighborhood + " k " + std::to_string(geometry.neighborhoods.k) +
           ", smoothing sigma " +
           (smooth > 0.f ? std::to_string(smooth) + " mean spacings" : std::string("none")) +
           ", input normals " + (ignoreInputNormals ? "ignored" : "kept") + ", normal signs " +
           (keepNormalSigns ? "kept" : "outward");
}

void addGeometryOptions(CLI::App& command, GeometryArguments& args)
{
    command.add_option("--k", args.geometry.neighborhoods.k,
                       "Neighbours per point: of a point at the median density (adaptive), or "
                       "of every point (fixed)")
        ->check(CLI::Range(std::size_t{6}, std::size_t{1000}))
        ->capture_default_str();
    command.add_option("--neighborhood", args.neighborhood,
                       "adaptive: one radius for the whole cloud, so the count follows the "
                       "local density (the paper's k / r^2 rule); fixed: the k nearest")
        ->check(CLI::IsMember({"adaptive", "fixed"}))
        ->capture_default_str();
    command.add_option("--method", args.method,
                       "Normal-curvature estimator: fit (signed least-squares fit over 8 "
                       "directions, 1/world units) or paper (revised PCA over 3 directions, "
                       "unsigned and scale-free)")
        ->check(CLI::IsMember({"paper", "fit"}))
        ->capture_default_str();
    command.add_option("--directions", args.geometry.curvature.directions,
                       "Tangent directions per point (0: 8 for fit, 3 for paper)")
        ->check(CLI::Range(std::size_t{0}, std::size_t{32}))
        ->capture_default_str();
    command.add_option("--smooth", args.smooth,
                       "Gaussian smoothing of the curvatures (Eq. 14), sigma in mean point "
                       "spacings; 0: none")
        ->type_name("SIGMA")
        ->check(numberIn(0.0, 100.0))
        ->capture_default_str();
    command.add_flag("--ignore-normals", args.ignoreInputNormals,
                     "Re-estimate every normal even when the input has normals");
    command.add_flag("--keep-normal-signs", args.keepNormalSigns,
                     "Do not flip components outward: input normals keep their sign, estimated "
                     "ones are only made consistent");
}

void addPrincipalDirectionsOption(CLI::App& command, GeometryArguments& args)
{
    command.add_flag("--principal-directions", args.geometry.curvature.principalDirections,
                     "Also write the principal directions as float d1x d1y d1z (of k1) and "
                     "d2x d2y d2z (of k2)");
}

} // namespace vdbseg::cli
