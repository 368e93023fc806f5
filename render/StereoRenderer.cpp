#include "render/StereoRenderer.h"

#include "core/Log.h"
#include "render/Layers.h"
#include "render/detail/ComputePointPass.h"
#include "render/detail/MeshPass.h"
#include "render/detail/Passes.h"
#include "render/detail/PointPacking.h"
#include "render/detail/PostPasses.h"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace pcvr::render {

StereoRenderer::StereoRenderer(const RenderSettings& settings) : mSettings(settings) {}

StereoRenderer::~StereoRenderer() = default;

Result<std::unique_ptr<StereoRenderer>> StereoRenderer::create(const RenderSettings& settings) {
    const int version = epoxy_gl_version();
    if (version < 45)
        return Error{
            ErrorKind::MissingRuntime, "OpenGL", "",
            "OpenGL 4.5 core is required (current context: " + std::to_string(version) + ")"};
    if (const std::string wrong = validate(settings); !wrong.empty())
        return badInput("render settings", "", wrong);
    std::unique_ptr<StereoRenderer> r(new StereoRenderer(settings));
    const bool measure = settings.method == RenderMethod::Auto && settings.measureAuto &&
                         settings.msaa == 0 && settings.stereo == StereoMode::TwoPass;
    if (settings.method == RenderMethod::Auto) {
        const char* name = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
        const std::string driver = name ? name : "an unnamed driver";
        r->mSettings.method = resolveMethod(settings);
        if (measure)
            logInfo("render.method auto: timing compute and points on the first frames on " +
                    driver);
        else
            logInfo("render.method auto: " + std::string(nameOf(r->mSettings.method)) + " on " +
                    driver);
    }
    const bool compute = r->mSettings.method == RenderMethod::Compute;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &r->mMaxTextureSize);
    GLint maxSamples = 0;
    glGetIntegerv(GL_MAX_SAMPLES, &maxSamples);
    if (settings.msaa > maxSamples)
        return Error{ErrorKind::MissingRuntime, "OpenGL", "msaa",
                     std::to_string(settings.msaa) + " samples asked, the driver offers " +
                         std::to_string(maxSamples)};
    r->mPasses.push_back(std::make_unique<detail::ClearPass>());
    if (settings.hiddenArea) r->mPasses.push_back(std::make_unique<detail::HiddenAreaPass>());
    // A focus technique's pass (docs/layers.md) draws the focus layers before the points.
    if (!compute && !settings.layers.empty() && settings.focus.technique != FocusTechnique::None)
        r->mPasses.push_back(std::make_unique<detail::PointPass>(r->mSettings, true));
    if (settings.lens) r->mPasses.push_back(std::make_unique<detail::LensPass>());
    if (compute)
        r->mPasses.push_back(std::make_unique<detail::ComputePointPass>(r->mSettings));
    else
        r->mPasses.push_back(std::make_unique<detail::PointPass>(r->mSettings));
    if (measure) {
        r->mTrial = std::make_unique<AutoTrial>();
        r->mTrial->slot = r->mPasses.size() - 1;
        RenderSettings other = r->mSettings;
        other.method = compute ? RenderMethod::Points : RenderMethod::Compute;
        if (compute)
            r->mTrial->other = std::make_unique<detail::PointPass>(other);
        else
            r->mTrial->other = std::make_unique<detail::ComputePointPass>(other);
        PCVR_TRY(r->mTrial->other->setup());
    }
    // Blueprint's outlines over the points (and any meshes, which go in before it).
    if (!compute && !settings.layers.empty() &&
        settings.focus.technique == FocusTechnique::Blueprint)
        r->mPasses.push_back(
            std::make_unique<detail::BlueprintOutlinePass>(settings.focus, settings.msaa));
    if (!compute && (settings.msaa > 0 || settings.stereo == StereoMode::SinglePass))
        r->mPasses.push_back(std::make_unique<detail::ResolvePass>());
    for (const auto& pass : r->mPasses) PCVR_TRY(pass->setup());
    r->mPointPasses = r->mPasses.size();
    r->mSettings.effects.clear();
    PCVR_TRY(r->setEffects(settings.effects));
    return r;
}

RenderMethod StereoRenderer::resolveMethod(const RenderSettings& settings) {
    if (settings.method != RenderMethod::Auto) return settings.method;
    // Layers and lenses are drawn by the point pipeline only.
    return settings.msaa > 0 || !settings.layers.empty() || settings.lens ? RenderMethod::Points
                                                                          : RenderMethod::Compute;
}

Status StereoRenderer::setEffects(std::vector<EffectSettings> effects) {
    if (const std::string wrong = validate(effects); !wrong.empty())
        return badInput("render settings", "effects", wrong);
    std::vector<std::unique_ptr<RenderPass>> passes;
    for (const EffectSettings& effect : effects) {
        std::unique_ptr<RenderPass> pass = detail::makeEffectPass(effect);
        PCVR_TRY(pass->setup());
        passes.push_back(std::move(pass));
    }
    mPasses.resize(mPointPasses);
    for (auto& pass : passes) mPasses.push_back(std::move(pass));
    mSettings.effects = std::move(effects);
    if (mSettings.effects.empty()) mScratch.clear();
    return Ok{};
}

void StereoRenderer::setLayer(std::size_t layer, bool visible, LayerPriority priority) {
    if (layer >= mSettings.layers.size()) return;
    mSettings.layers[layer].visible = visible;
    mSettings.layers[layer].priority = priority;
}

Status StereoRenderer::setLens(std::optional<Lens> lens) {
    if (lens && !(std::isfinite(lens->radiusM) && lens->radiusM > 0.0))
        return badInput("", "lens.radius_m", "must be positive");
    if (!mSettings.lens) {
        if (mSettings.method == RenderMethod::Compute && !mTrial)
            return badInput("", "lens", "drawn by the point pipeline only (render.method points)");
        // The lens pass and the lens test are the point pipeline's: a measured auto trial ends
        // with it.
        if (mTrial) {
            if (mSettings.method == RenderMethod::Compute) {
                std::swap(mPasses[mTrial->slot], mTrial->other);
                mSettings.method = RenderMethod::Points;
            }
            mTrial.reset();
            logInfo("render.method auto: points (a lens needs the point pipeline)");
        }
        RenderSettings settings = mSettings;
        settings.lens = true;
        auto pass = std::make_unique<detail::LensPass>();
        PCVR_TRY(pass->setup());
        PCVR_TRY(rebuildPoints(settings));
        const auto points = std::find_if(mPasses.begin(), mPasses.begin() + mPointPasses,
                                         [](const auto& p) { return p->name() == "points"; });
        mPasses.insert(points, std::move(pass));
        ++mPointPasses;
        mSettings.lens = true;
    }
    mLens = lens;
    return Ok{};
}

Status StereoRenderer::removeLens() {
    if (!mSettings.lens) return Ok{};
    RenderSettings settings = mSettings;
    settings.lens = false;
    PCVR_TRY(rebuildPoints(settings));
    const auto lens = std::find_if(mPasses.begin(), mPasses.begin() + mPointPasses,
                                   [](const auto& p) { return p->name() == "lens"; });
    if (lens != mPasses.begin() + mPointPasses) {
        mPasses.erase(lens);
        --mPointPasses;
    }
    mSettings.lens = false;
    mLens.reset();
    return Ok{};
}

Status StereoRenderer::setPrimitive(Primitive primitive) {
    if (primitive == mSettings.primitive) return Ok{};
    RenderSettings settings = mSettings;
    settings.primitive = primitive;
    return rebuildPoints(settings);
}

Status StereoRenderer::setPointSize(const PointSize& size) {
    RenderSettings settings = mSettings;
    settings.pointSize = size;
    if (const std::string wrong = validate(settings); !wrong.empty())
        return badInput("", "render.point_size", wrong);
    return rebuildPoints(settings);
}

Status StereoRenderer::rebuildPoints(const RenderSettings& settings) {
    const auto make = [&](RenderMethod method) -> Result<std::unique_ptr<RenderPass>> {
        RenderSettings s = settings;
        s.method = method;
        std::unique_ptr<RenderPass> pass;
        if (method == RenderMethod::Compute)
            pass = std::make_unique<detail::ComputePointPass>(s);
        else
            pass = std::make_unique<detail::PointPass>(s);
        PCVR_TRY(pass->setup());
        return pass;
    };
    auto pass = make(settings.method);
    if (!pass) return pass.error();
    // While render.method auto is measured, the method waiting for its frames changes too.
    std::unique_ptr<RenderPass> other;
    if (mTrial) {
        auto made = make(settings.method == RenderMethod::Compute ? RenderMethod::Points
                                                                  : RenderMethod::Compute);
        if (!made) return made.error();
        other = std::move(made).value();
    }
    const auto points = std::find_if(mPasses.begin(), mPasses.begin() + mPointPasses,
                                     [](const auto& p) { return p->name() == "points"; });
    assert(points != mPasses.begin() + mPointPasses);
    // The focus pass draws the focus points in the scene's primitive and size too.
    const std::string_view focusName = nameOf(settings.focus.technique);
    const auto focus = std::find_if(mPasses.begin(), points,
                                    [&](const auto& p) { return p->name() == focusName; });
    if (focus != points) {
        auto made = std::make_unique<detail::PointPass>(settings, true);
        PCVR_TRY(made->setup());
        *focus = std::move(made);
    }
    *points = std::move(pass).value();
    if (mTrial) mTrial->other = std::move(other);
    mSettings.primitive = settings.primitive;
    mSettings.pointSize = settings.pointSize;
    mSettings.lens = settings.lens;
    return Ok{};
}

std::size_t StereoRenderer::targetBytes() const {
    const auto bytesOf = [](const std::vector<ViewTarget>& targets, int samples) {
        std::size_t bytes = 0;
        for (const ViewTarget& t : targets)
            if (t.valid())  // RGBA8 and 32-bit float depth
                bytes += std::size_t{8} * static_cast<std::size_t>(t.width) * t.height *
                         static_cast<std::size_t>(std::max(1, samples));
        return bytes;
    };
    std::size_t bytes =
        bytesOf(mTargets, 1) + bytesOf(mIntermediate, mSettings.msaa) + bytesOf(mScratch, 1);
    for (const auto& pass : mPasses) bytes += pass->targetBytes();
    return bytes;
}

CloudId StereoRenderer::addCloud(const cloud::PointChunk& points, int colorDepth, int sceneCloud,
                                 std::span<const std::uint8_t> changed) {
    const CloudId id{mNextCloud++};
    detail::PackedCloud packed = detail::packPoints(points, colorDepth, mSettings.color);
    if (!mSettings.layers.empty())
        detail::applyLayers(
            mSettings.layers, layersOf(mSettings.layers, sceneCloud, points, changed),
            packed.points.data(), [&](std::size_t l) {
                return detail::packPoints(points, colorDepth, *mSettings.layers[l].color).points;
            });
    GpuCloud gpu;
    gpu.origin = packed.origin;
    gpu.pointCount = packed.points.size();
    Box3d bounds;
    for (const glm::dvec3& p : points.position) bounds.extend(p);
    const double mean = pointSpacingM(bounds, gpu.pointCount);
    std::vector<glm::vec3> offsets(packed.points.size());
    for (std::size_t i = 0; i < offsets.size(); ++i)
        offsets[i] = glm::vec3(packed.points[i].offset[0], packed.points[i].offset[1],
                               packed.points[i].offset[2]);
    gpu.spacingM = std::max(mean, cloud::closingSpacingM(offsets, mean));
    if (gpu.pointCount > 0) {
        gpu.vertices = gl::Buffer::create(packed.points.size() * sizeof(detail::PackedPoint),
                                          packed.points.data());
        gpu.vertexArray = gl::VertexArray::create();
        gpu.vertexArray.bindBuffer(0, gpu.vertices, 0, sizeof(detail::PackedPoint));
        gpu.vertexArray.attribute(0, 0, 3, GL_FLOAT, false, offsetof(detail::PackedPoint, offset));
        gpu.vertexArray.attribute(1, 0, 4, GL_UNSIGNED_BYTE, true,
                                  offsetof(detail::PackedPoint, rgba));
    }
    mClouds.emplace(id, std::move(gpu));
    return id;
}

std::vector<const GpuCloud*> StereoRenderer::gpuClouds() const {
    std::vector<const GpuCloud*> clouds;
    clouds.reserve(mClouds.size());
    for (const auto& [id, cloud] : mClouds) clouds.push_back(&cloud);
    return clouds;
}

void StereoRenderer::removeCloud(CloudId id) {
    mClouds.erase(id);
}

std::optional<glm::dvec3> StereoRenderer::cloudOrigin(CloudId id) const {
    auto it = mClouds.find(id);
    if (it == mClouds.end()) return std::nullopt;
    return it->second.origin;
}

Result<MeshId> StereoRenderer::addMesh(std::shared_ptr<const mesh::Model> model,
                                       const mesh::Placement& placement) {
    assert(model);
    const auto points = std::find_if(mPasses.begin(), mPasses.begin() + mPointPasses,
                                     [](const auto& p) { return p->name() == "points"; });
    assert(points != mPasses.begin() + mPointPasses);
    if (std::none_of(mPasses.begin(), mPasses.begin() + mPointPasses,
                     [](const auto& p) { return p->name() == "meshes"; })) {
        auto pass = std::make_unique<detail::MeshPass>();
        PCVR_TRY(pass->setup());
        // After the points (and before any resolve): the auto trial's slot is the points'.
        mPasses.insert(points + 1, std::move(pass));
        ++mPointPasses;
    }
    GpuMesh gpu;
    gpu.placement = placement;
    gpu.vertices =
        gl::Buffer::create(model->vertices.size() * sizeof(mesh::Vertex), model->vertices.data());
    gpu.indices =
        gl::Buffer::create(model->indices.size() * sizeof(std::uint32_t), model->indices.data());
    gpu.vertexArray = gl::VertexArray::create();
    gpu.vertexArray.bindBuffer(0, gpu.vertices, 0, sizeof(mesh::Vertex));
    gpu.vertexArray.attribute(0, 0, 3, GL_FLOAT, false, offsetof(mesh::Vertex, position));
    gpu.vertexArray.attribute(1, 0, 3, GL_FLOAT, false, offsetof(mesh::Vertex, normal));
    gpu.vertexArray.attribute(2, 0, 2, GL_FLOAT, false, offsetof(mesh::Vertex, uv));
    glVertexArrayElementBuffer(gpu.vertexArray.id(), gpu.indices.id());
    for (const mesh::Texture& t : model->textures) {
        gl::Texture texture = gl::Texture::createMipmapped2D(GL_RGBA8, t.width, t.height);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
        glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
        glBindBuffer(GL_PIXEL_UNPACK_BUFFER, 0);
        glTextureSubImage2D(texture.id(), 0, 0, 0, t.width, t.height, GL_RGBA, GL_UNSIGNED_BYTE,
                            t.rgba.data());
        glGenerateTextureMipmap(texture.id());
        gpu.textures.push_back(std::move(texture));
    }
    gpu.model = std::move(model);
    const MeshId id{mNextMesh++};
    mMeshes.emplace(id, std::move(gpu));
    return id;
}

void StereoRenderer::setMeshPlacement(MeshId id, const mesh::Placement& placement) {
    if (auto it = mMeshes.find(id); it != mMeshes.end()) it->second.placement = placement;
}

void StereoRenderer::removeMesh(MeshId id) {
    mMeshes.erase(id);
}

void StereoRenderer::setHiddenArea(int viewIndex, std::vector<glm::vec2> triangles) {
    if (viewIndex < 0) return;
    if (mHiddenArea.size() <= static_cast<std::size_t>(viewIndex))
        mHiddenArea.resize(viewIndex + 1);
    mHiddenArea[viewIndex] = std::move(triangles);
}

std::vector<std::string> StereoRenderer::passNames() const {
    std::vector<std::string> names;
    for (const auto& pass : mPasses) names.emplace_back(pass->name());
    return names;
}

void StereoRenderer::prepareDrawTargets(std::span<const View> views) {
    mDraw.assign(views.size(), DrawTarget{});
    // The compute method draws every view in one dispatch into the views' own targets.
    mSinglePass = mSettings.method != RenderMethod::Compute &&
                  mSettings.stereo == StereoMode::SinglePass && views.size() == 2 &&
                  mTargets[0].valid() && mTargets[1].valid() && views[0].width == views[1].width &&
                  views[0].height == views[1].height && 2 * views[0].width <= mMaxTextureSize;
    const int samples = mSettings.msaa;
    if (mSinglePass) {
        mIntermediate.resize(1);
        shapeTarget(mIntermediate[0], 2 * views[0].width, views[0].height, samples);
        for (std::size_t v = 0; v < 2; ++v)
            mDraw[v] =
                DrawTarget{&mIntermediate[0].framebuffer, static_cast<int>(v) * views[0].width, 0,
                           views[v].width, views[v].height};
        return;
    }
    if (samples >= 2) mIntermediate.resize(views.size());
    for (std::size_t v = 0; v < views.size(); ++v) {
        const ViewTarget& target = mTargets[v];
        if (!target.valid()) continue;
        const gl::Framebuffer* fb = &target.framebuffer;
        if (samples >= 2) {
            shapeTarget(mIntermediate[v], target.width, target.height, samples);
            fb = &mIntermediate[v].framebuffer;
        }
        mDraw[v] = DrawTarget{fb, 0, 0, target.width, target.height};
    }
}

void StereoRenderer::prepareTargets(std::span<const View> views) {
    mTargets.resize(views.size());
    for (std::size_t i = 0; i < views.size(); ++i) {
        const View& view = views[i];
        ViewTarget& target = mTargets[i];
        const bool usable = view.width > 0 && view.height > 0 && view.width <= mMaxTextureSize &&
                            view.height <= mMaxTextureSize;
        if (!usable) {
            target = ViewTarget{};
            continue;
        }
        shapeTarget(target, view.width, view.height, 0);
    }
    if (!mSettings.effects.empty()) {
        mScratch.resize(views.size());
        for (std::size_t i = 0; i < views.size(); ++i) {
            if (mTargets[i].valid())
                shapeTarget(mScratch[i], mTargets[i].width, mTargets[i].height, 0);
            else
                mScratch[i] = ViewTarget{};
        }
    }
    prepareDrawTargets(views);
}

FrameTimes StereoRenderer::render(std::span<const View> views) {
    return renderFrame(views, nullptr, {}, nullptr);
}

FrameTimes StereoRenderer::render(std::span<const View> views, const ChunkPool& pool,
                                  std::span<const DrawNode> nodes, const SizeTree* sizeTree) {
    return renderFrame(views, &pool, nodes, sizeTree);
}

FrameTimes StereoRenderer::renderFrame(std::span<const View> views, const ChunkPool* pool,
                                       std::span<const DrawNode> nodes, const SizeTree* sizeTree) {
    // Profiling numbers are the one place a clock is read: they describe the run, not its logic.
    const auto start = std::chrono::steady_clock::now();
    prepareTargets(views);
    std::vector<const GpuCloud*> clouds;
    clouds.reserve(mClouds.size());
    for (const auto& [id, cloud] : mClouds) clouds.push_back(&cloud);

    FrameTimes times;
    times.frame = mTimer.nextFrame();
    std::vector<std::span<const glm::vec2>> hidden(views.size());
    for (std::size_t v = 0; v < views.size() && v < mHiddenArea.size(); ++v)
        hidden[v] = mHiddenArea[v];
    FrameContext frame{views, mTargets, mDraw, mScratch, mSinglePass, hidden, clouds, mSettings};
    std::vector<const GpuMesh*> meshes;
    meshes.reserve(mMeshes.size());
    for (const auto& [id, m] : mMeshes) meshes.push_back(&m);
    frame.meshes = meshes;
    frame.pool = pool;
    frame.nodes = nodes;
    if (sizeTree && !sizeTree->nodes.empty() && mSettings.pointSize.mode == SizeMode::Adaptive) {
        const std::size_t bytes = sizeTree->nodes.size() * sizeof(SizeNode);
        if (bytes > mSizeTreeBytes) {
            mSizeTreeBytes = std::max(bytes, 2 * mSizeTreeBytes);
            mSizeTree = gl::Buffer::create(mSizeTreeBytes, nullptr, GL_DYNAMIC_STORAGE_BIT);
        }
        mSizeTree.update(0, bytes, sizeTree->nodes.data());
        glBindBufferRange(GL_SHADER_STORAGE_BUFFER, kSizeTreeBinding, mSizeTree.id(), 0,
                          static_cast<GLsizeiptr>(bytes));
        frame.sizeTree = sizeTree;
    }
    frame.lens = mLens ? &*mLens : nullptr;
    frame.timer = &mTimer;
    mTimer.beginFrame();
    double trialMs = 0.0;
    for (std::size_t i = 0; i < mPasses.size(); ++i) {
        const bool timed = mTrial && i == mTrial->slot;
        if (timed) glFinish();
        const auto passStart = std::chrono::steady_clock::now();
        {
            PassScope scope(&mTimer, mPasses[i]->name());
            mPasses[i]->execute(frame);
        }
        if (timed) {
            glFinish();
            trialMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() -
                                                                passStart)
                          .count();
        }
    }
    mTimer.endFrame();
    if (mTrial) advanceTrial(trialMs, frame.pointsDrawn);
    glFlush();
    times.pointsDrawn = frame.pointsDrawn;
    times.trianglesDrawn = frame.trianglesDrawn;
    times.batches = frame.batches;
    times.batchesDrawn = frame.batchesDrawn;
    times.cpuMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();

    const std::optional<TimedFrame>& gpu =
        mSettings.syncGpuTimes ? mTimer.waitAll() : mTimer.latest();
    if (gpu) {
        times.gpuValid = true;
        times.gpuFrame = gpu->frame;
        times.gpuMs = gpu->totalMs();
        times.passes = gpu->passes;
        times.parts = gpu->parts;
    }
    return times;
}

void StereoRenderer::advanceTrial(double pointsMs, std::uint64_t points) {
    AutoTrial& t = *mTrial;
    const int method = mSettings.method == RenderMethod::Compute ? 1 : 0;
    // Both methods are compared on frames of about the same points: while streaming fills the
    // pool or the budget moves, the samples start over.
    if (points > 0 && t.frame >= 2) {
        const double ref = static_cast<double>(t.points);
        if (t.points == 0 || std::abs(static_cast<double>(points) - ref) > 0.25 * ref) {
            t.points = points;
            t.ms[0].clear();
            t.ms[1].clear();
        }
        t.ms[method].push_back(pointsMs);
    }
    ++t.frame;
    const auto swap = [&] {
        std::swap(mPasses[t.slot], t.other);
        mSettings.method = mSettings.method == RenderMethod::Compute ? RenderMethod::Points
                                                                     : RenderMethod::Compute;
    };
    const bool measured = t.ms[0].size() >= kAutoTrialFrames && t.ms[1].size() >= kAutoTrialFrames;
    if (!measured && t.frame < kAutoTrialMaxFrames) {
        swap();
        return;
    }
    const auto median = [](std::vector<double> v) {
        if (v.empty()) return 0.0;
        std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
        return v[v.size() / 2];
    };
    const double pointsPassMs = median(t.ms[0]), computeMs = median(t.ms[1]);
    RenderMethod faster = computeMs <= pointsPassMs ? RenderMethod::Compute : RenderMethod::Points;
    if (t.ms[0].empty() || t.ms[1].empty()) faster = resolveMethod(mSettings);
    if (faster != mSettings.method) swap();
    char line[200];
    std::snprintf(line, sizeof line,
                  "render.method auto: %s (points pass, median of %zu and %zu frames of about %llu "
                  "points: compute %.1f ms, points %.1f ms)",
                  std::string(nameOf(faster)).c_str(), t.ms[1].size(), t.ms[0].size(),
                  static_cast<unsigned long long>(t.points), computeMs, pointsPassMs);
    logInfo(line);
    mTrial.reset();
}

std::optional<TimedFrame> StereoRenderer::waitGpuTimes() {
    return mTimer.waitAll();
}

unsigned StereoRenderer::colorTexture(int viewIndex) const {
    if (viewIndex < 0 || viewIndex >= viewCount()) return 0;
    return mTargets[viewIndex].color.id();
}

unsigned StereoRenderer::depthTexture(int viewIndex) const {
    if (viewIndex < 0 || viewIndex >= viewCount()) return 0;
    return mTargets[viewIndex].depth.id();
}

namespace {
template <typename T>
void flipRows(std::vector<T>& data, std::size_t rowElements, int height) {
    for (int y = 0; y < height / 2; ++y)
        std::swap_ranges(data.begin() + y * rowElements, data.begin() + (y + 1) * rowElements,
                         data.begin() + (height - 1 - y) * rowElements);
}
}  // namespace

Image StereoRenderer::readColor(int viewIndex) const {
    if (viewIndex < 0 || viewIndex >= viewCount()) return Image{};
    const ViewTarget& target = mTargets[viewIndex];
    if (!target.valid()) return Image{};
    Image image{target.width, target.height, 4, {}};
    image.pixels.resize(static_cast<std::size_t>(target.width) * target.height * 4);
    glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glGetTextureImage(target.color.id(), 0, GL_RGBA, GL_UNSIGNED_BYTE,
                      static_cast<GLsizei>(image.pixels.size()), image.pixels.data());
    // GL's rows run bottom to top; Image's run top to bottom.
    flipRows(image.pixels, static_cast<std::size_t>(target.width) * 4, target.height);
    return image;
}

std::vector<float> StereoRenderer::readDepth(int viewIndex) const {
    if (viewIndex < 0 || viewIndex >= viewCount()) return {};
    const ViewTarget& target = mTargets[viewIndex];
    if (!target.valid()) return {};
    std::vector<float> depth(static_cast<std::size_t>(target.width) * target.height);
    glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glGetTextureImage(target.depth.id(), 0, GL_DEPTH_COMPONENT, GL_FLOAT,
                      static_cast<GLsizei>(depth.size() * sizeof(float)), depth.data());
    flipRows(depth, static_cast<std::size_t>(target.width), target.height);
    return depth;
}

}  // namespace pcvr::render
