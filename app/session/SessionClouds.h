#pragma once
// A scene's clouds loaded for a session: plain files on the renderer, stores through StoreClouds,
// and the locomotion bounded by them.

#include "app/session/CloudUnits.h"
#include "app/session/Scene.h"
#include "cloud/store/LodSource.h"
#include "core/Math.h"
#include "core/Result.h"
#include "interaction/Measurement.h"
#include "locomotion/Config.h"
#include "locomotion/Locomotion.h"
#include "locomotion/SurfacePick.h"
#include "render/StereoRenderer.h"
#include "render/StoreClouds.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <vector>

namespace pcvr::session {

/** A scene cloud's LOD source opened before SessionClouds::load (by sceneUnitToMetre, for the
 *  scene's units), handed to load so that it is not opened again: over HTTP a second open would
 *  fetch the header, VLRs, hierarchy and root node a second time. */
struct OpenedCloud {
    std::filesystem::path path;                ///< as the scene names it (Scene::clouds)
    std::unique_ptr<cloud::LodSource> source;  ///< null: nothing opened
};

/** Plain files are read whole and handed to the renderer (at most kMaxPlainPoints each; a larger
 *  one is BadInput naming `pcvr build`); LOD stores are opened and drawn through
 *  render::StoreClouds. Movable; the locomotion's surface pick lives on the heap, so it stays
 *  valid across moves. */
struct SessionClouds {
    /** Points a plain file may hold here; larger clouds have to be built into a LOD store. */
    static constexpr std::size_t kMaxPlainPoints = std::size_t{200} << 20;

    /** Needs the renderer's GL context current. loco is the scene's locomotion (with any
     *  command-line override); without its own box, moves are bounded by the clouds' bounds.
     *  streaming: how the stores stream and draw (synchronous for replays; live sessions must
     *  not wait on disk reads). opened: a source sceneUnitToMetre opened, taken for the scene
     *  cloud of its path instead of opening it again. Read errors are returned. */
    static Result<SessionClouds> load(const Scene& scene, const locomotion::Config& loco,
                                      render::StereoRenderer& renderer,
                                      const render::StoreCloudsSettings& streaming,
                                      OpenedCloud opened = {});

    /** Draws one frame: through the stores when the scene has any (plain files are drawn with
     *  them), else the renderer's resident clouds. Errors are StoreClouds::render's. */
    Result<render::FrameTimes> render(render::StereoRenderer& renderer,
                                      std::span<const View> views);

    /** World point to the first cloud's own coordinates, the ones measurements are written in
     *  (interaction::measurementsJson's toCloud): a geographic or geocentric cloud's local frame
     *  back to its CRS (degrees, or ECEF); heights moved into the horizontal unit back into the
     *  CRS's vertical one; empty (the identity) otherwise. The scene is viewed in the first
     *  cloud's frame, so one map serves every measurement. Stays valid after this is moved. */
    interaction::PointMap toFirstCloud() const;

    Box3d bounds;  ///< of all the scene's clouds, world units
    /** Per cloud, in Scene::clouds order: its file's units (CRS or clouds[].units) and, for
     *  geographic coordinates, the local frame its points were moved into. */
    std::vector<CloudUnits> units;
    /** Metres per world unit: the first cloud's horizontal unit (1 in a local frame). The
     *  rig's scale is start.scale / unitToMetre, so one tracking metre is one metre of the
     *  data; a length measured in world units times unitToMetre is metres, and is itself in
     *  the file's unit (units[i].name) unless the cloud has a local frame. */
    double unitToMetre = 1.0;
    std::uint64_t pointsLoaded = 0;  ///< plain files' points plus the stores' sizes
    /** Per plain file, in the renderer's cloud order: its points as loaded (world units, in a
     *  local frame for geographic data), index for index with the renderer's: the exact
     *  coordinates a point pick reports (24 bytes a point). */
    std::vector<std::vector<glm::dvec3>> plainPositions;
    std::unique_ptr<render::StoreClouds> stores;  ///< null when the scene names no store
    /** The surface pick when the scene snaps targets to the surface (a store gives its top
     *  levels), else null; declared before locomotion, which points at it. */
    std::unique_ptr<locomotion::PointSetPick> pick;
    std::unique_ptr<locomotion::Locomotion> locomotion;  ///< never null after load()
};

/** Metres per world unit of the scene, as SessionClouds::load will find it (SessionClouds::
 *  unitToMetre): the first cloud's clouds[].units, else its file's or store's CRS units, else 1
 *  (also for geographic clouds, viewed in metres, and for generated scans not made yet). Errors
 *  are those of opening the first cloud's header. Where that opens a LOD source (a URL or a
 *  store) and opened is given, the source is kept there for SessionClouds::load. */
Result<double> sceneUnitToMetre(const Scene& scene, OpenedCloud* opened = nullptr);

/** The rig at the first frame: the scene's start, or (without one) the eyes above and outside
 *  the clouds' bounds: south of them by a fifth of their width (at least half a metre), a tenth
 *  of it above their top, looking north across them. Its scale is start.scale / unitToMetre
 *  (world units per tracking metre). */
Rig startRig(const Scene& scene, const Box3d& cloudBounds, double unitToMetre = 1.0);

/** Where the eyes are at the first frame: startRig's floor position raised by a standing eye
 *  height (1.7 tracking metres, in world units by the rig's scale). */
glm::dvec3 startEye(const Scene& scene, const Box3d& cloudBounds, double unitToMetre = 1.0);

/** Locomotion for clouds of this size (world units times unitToMetre): teleport within a room
 *  (at most 30 m across), else flying; speeds rise with the size, so crossing takes about 15 s
 *  of full trigger (at least the defaults). */
locomotion::Config locomotionForSize(const Box3d& cloudBounds, double unitToMetre);

}  // namespace pcvr::session
