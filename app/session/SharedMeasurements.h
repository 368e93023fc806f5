#pragma once
// A session joined to a `pcvr serve` server's shared measurements (`pcvr view --server URL`,
// `pcvr replay --server URL`): the measurements its user ends are posted, the others' are taken
// in, both off the frame thread (docs/serve.md, "Joining from a session").

#include "core/Math.h"
#include "core/Result.h"
#include "interaction/Measurement.h"

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace pcvr::session {

/** The transport to one server's shared list; serve/Join.h gives it over HTTP. Its calls block
 *  (bounded by the transport's timeouts); SharedMeasurements makes them from one thread at a
 *  time. */
class MeasurementLink {
  public:
    virtual ~MeasurementLink() = default;
    /** The server's URL, for messages. */
    virtual std::string url() const = 0;
    /** GET /scene's JSON text; Other when no answer came or the answer was not 200. */
    virtual Result<std::string> scene() = 0;
    /** The list and its revision (X-Pcvr-Revision). */
    struct List {
        std::string body;  ///< measurements.json
        std::string revision;
    };
    /** GET /measurements, telling the revision already held (empty: none): nullopt when the
     *  server says it is unchanged (304); Other when no answer came or another status. */
    virtual Result<std::optional<List>> measurements(const std::string& revision) = 0;
    /** POST /measurements with body (measurements.json); Other when it was not taken (201). */
    virtual Status post(const std::string& body) = 0;
};

/** One session's share of a server's measurements. Posting and polling run on a thread of its
 *  own, so a slow or vanished server never holds a frame: a frame only queues (send) and reads
 *  the last list taken (others). A server that stops answering is logged once, and again when it
 *  answers again; unsent measurements stay queued until then. Points are world units of the
 *  scene, which must be the server's (join checks the bounds). Deletions stay local (the server
 *  keeps what it was sent). Thread-safe. */
class SharedMeasurements {
  public:
    /** How often the list is asked for; each ask sends the revision held, so an unchanged list
     *  costs a header. */
    static constexpr std::chrono::milliseconds kPollInterval{500};

    /** Asks the server for its scene (blocking: before the first frame) and starts the thread.
     *  BadInput (file: the URL, where "/scene") when its bounds (world units) or unit_to_metre
     *  differ from bounds and unitToMetre by more than 1e-6 of the bounds' extent: the server
     *  shows other data, and a point of one is no point of the other; Other when it does not
     *  answer. */
    static Result<std::unique_ptr<SharedMeasurements>> join(std::shared_ptr<MeasurementLink> link,
                                                            const Box3d& bounds,
                                                            double unitToMetre);
    /** Stops the thread (a call under way ends at its timeout). */
    ~SharedMeasurements();
    SharedMeasurements(const SharedMeasurements&) = delete;
    SharedMeasurements& operator=(const SharedMeasurements&) = delete;

    /** Queues m (world units) to be posted; returns at once. */
    void send(const interaction::Measurement& m);
    /** The server's measurements but those this session sent (matched by their points), as last
     *  taken: never null, empty before the first answer. */
    std::shared_ptr<const std::vector<interaction::Measurement>> others() const;
    /** Posts what is queued and takes the list once more, waiting at most timeout for it (the
     *  session's end, so its measurements.json holds the latest list). False when that did not
     *  happen in time or the server did not answer. */
    bool flush(std::chrono::milliseconds timeout);
    /** Whether the last exchange with the server succeeded. */
    bool reachable() const;

  private:
    SharedMeasurements(std::shared_ptr<MeasurementLink> link, double unitToMetre);
    void loop();
    /** One round: post the queue, then ask for the list. Whether the server answered. */
    bool exchange();
    /** Logs a change between reachable and not. */
    void noteReachable(bool ok, const std::string& why);

    std::shared_ptr<MeasurementLink> mLink;
    double mUnitToMetre = 1.0;
    mutable std::mutex mMutex;
    std::condition_variable mWake;  ///< a send, a flush or the end
    std::condition_variable mDone;  ///< a round ended
    std::deque<interaction::Measurement> mQueue;
    /** Points of the measurements the server took from this session (thread only). */
    std::vector<std::vector<glm::dvec3>> mSent;
    std::shared_ptr<const std::vector<interaction::Measurement>> mOthers;
    std::string mRevision;       ///< of the list held (thread only)
    std::uint64_t mStarted = 0;  ///< rounds begun
    std::uint64_t mRounds = 0;   ///< rounds ended
    bool mKick = false;          ///< a round is wanted now (a send, a flush)
    bool mReachable = true;
    bool mStop = false;
    std::thread mThread;
};

}  // namespace pcvr::session
