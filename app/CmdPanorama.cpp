// pcvr panorama SCENE|FILE... --out DIR [--at x,y,z]: a mono or omni-directional stereo panorama
// of a scene, drawn headlessly as `pcvr serve` draws it, written as PNG or JPEG.

#include "app/Commands.h"
#include "app/session/Scene.h"
#include "core/AtomicFile.h"
#include "core/Log.h"
#include "render/GlContext.h"
#include "serve/Panorama.h"

#include <filesystem>
#include <string_view>

namespace pcvr::app {
namespace {

struct PanoramaArgs {
    std::vector<std::string> inputs;
    std::string store;
    std::uint64_t storeAbove = 0;
    bool storeAboveGiven = false;
    std::vector<double> at;
    std::string out;
    serve::PanoramaRequest request;
    std::string format = "png";
    int quality = 90;
};

int panorama(PanoramaArgs a) {
    auto scene = session::openInputs(
        a.inputs, a.store, a.storeAboveGiven ? std::optional(a.storeAbove) : std::nullopt);
    if (!scene) return reportError(scene.error());
    auto context = render::GlContext::createHeadless();
    if (!context) return reportError(context.error());
    auto renderer = serve::PanoramaRenderer::create(*scene);
    if (!renderer) return reportError(renderer.error());
    a.request.centreWorld =
        a.at.empty() ? (*renderer)->startCentre() : glm::dvec3(a.at[0], a.at[1], a.at[2]);
    auto pano = (*renderer)->render(a.request);
    if (!pano) return reportError(pano.error());
    const bool jpeg = a.format == "jpeg";
    auto bytes = render::encodeImage(
        pano->image, jpeg ? render::ImageFormat::Jpeg : render::ImageFormat::Png, a.quality);
    if (!bytes) return reportError(bytes.error());
    std::error_code ec;
    std::filesystem::create_directories(a.out, ec);
    const std::filesystem::path file =
        std::filesystem::path(a.out) /
        (std::string(a.request.stereo ? "stereo" : "mono") + (jpeg ? ".jpg" : ".png"));
    auto written = AtomicFile::create(file);
    if (!written) return reportError(written.error());
    const Status ok = written->write(
        std::string_view(reinterpret_cast<const char*>(bytes->data()), bytes->size()));
    if (!ok) return reportError(ok.error());
    const Status committed = written->commit();
    if (!committed) return reportError(committed.error());
    logInfo("panorama " + std::to_string(pano->image.width) + "x" +
            std::to_string(pano->image.height) + " (" + std::to_string(pano->views) +
            " views) drawn in " + std::to_string(pano->renderMs) + " ms, stitched in " +
            std::to_string(pano->stitchMs) + " ms on " + (*context)->rendererName() + ", " +
            std::to_string(bytes->size()) + " bytes: " + file.string());
    return 0;
}

}  // namespace

void addPanoramaCommand(CLI::App& app, int& exitCode) {
    auto* cmd = app.add_subcommand(
        "panorama", "a mono or omni-directional stereo panorama of a scene, as `serve` draws it");
    auto a = std::make_shared<PanoramaArgs>();
    cmd->add_option("SCENE", a->inputs,
                    "a scene file (JSON), or point cloud files and LOD stores with defaults")
        ->required();
    cmd->add_option("--out", a->out, "output folder (mono.png, stereo.png, or .jpg)")->required();
    cmd->add_option("--at", a->at, "the centre x,y,z in world units (default: the start eye)")
        ->expected(3)
        ->delimiter(',');
    cmd->add_option("--heading", a->request.headingDeg,
                    "azimuth at the image's centre, degrees counter-clockwise from +y");
    cmd->add_option("--width", a->request.width, "pixels of each eye's image (height: half)");
    cmd->add_flag("--stereo", a->request.stereo,
                  "omni-directional stereo: left eye on top, right below");
    cmd->add_option("--strips", a->request.strips, "stereo: image strips along the circle");
    cmd->add_option("--ipd", a->request.ipdM, "stereo: the viewing circle's diameter, metres");
    cmd->add_option("--style", a->request.style,
                    "a named style of the scene (its \"styles\"), or post effects: scene (its "
                    "own), none, or names joined by + (fill+edl)");
    cmd->add_option("--format", a->format, "png or jpeg")->check(CLI::IsMember({"png", "jpeg"}));
    cmd->add_option("--quality", a->quality, "JPEG quality")->check(CLI::Range(1, 100));
    addStoreOptions(*cmd, a->store, a->storeAbove, a->storeAboveGiven);
    cmd->callback([&exitCode, a] { exitCode = panorama(*a); });
}

}  // namespace pcvr::app
