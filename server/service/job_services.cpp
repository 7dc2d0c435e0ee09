// The services' job queue: submitting work, the worker threads, a job's end (saved in the
// session store with its result file), and looking jobs up (this process's, or earlier starts'
// and other replicas' from the store).
#include <iostream>

#include "service/services.h"

namespace stsculpt::server {

// ---- jobs

std::shared_ptr<Job> Services::submit(const std::string& owner, const std::string& kind, std::function<void(Job&)> work,
                                      const std::string& animation)
{
    auto job = std::make_shared<Job>();
    job->id = new_id('j');
    job->owner = owner;
    job->kind = kind;
    job->animation = animation;
    // Saved before the 202 that names it: after a restart the job is reported, as cut off.
    sessions_->add_job({.id = job->id,
                        .owner = owner,
                        .kind = kind,
                        .animation = animation,
                        .instance = database_->instance,
                        .created_unix = unix_now()});
    if (kind == "export") expire_results();
    {
        std::lock_guard lock(jobs_mutex_);
        // Forget the oldest finished jobs beyond a bound, so that a long-running server does not
        // accumulate results (export zips) forever.
        if (jobs_.size() > 1000) {
            for (auto it = jobs_.begin(); it != jobs_.end() && jobs_.size() > 500;)
                it = it->second->finished() ? jobs_.erase(it) : std::next(it);
        }
        jobs_[job->id] = job;
        queue_.emplace_back(job, std::move(work));
    }
    jobs_changed_.notify_one();
    return job;
}

void Services::worker_loop()
{
    for (;;) {
        std::shared_ptr<Job> job;
        std::function<void(Job&)> work;
        {
            std::unique_lock lock(jobs_mutex_);
            jobs_changed_.wait(lock, [&] { return shutting_down_ || !queue_.empty(); });
            if (queue_.empty()) return;  // shutting down and nothing left
            job = std::move(queue_.front().first);
            work = std::move(queue_.front().second);
            queue_.pop_front();
        }
        const auto finish = [&](JobState s) { finish_job(*job, s); };
        if (job->cancel || shutting_down_) {
            finish(JobState::cancelled);
            continue;
        }
        {
            std::lock_guard l(job->mutex);
            job->state = JobState::running;
            ++job->version;
        }
        job->changed.notify_all();
        try {
            work(*job);
            finish(JobState::done);
        } catch (const CancelledError&) {
            finish(JobState::cancelled);
        } catch (const Error& e) {
            {
                std::lock_guard l(job->mutex);
                job->error = e.what();
                job->exception = std::current_exception();
            }
            finish(JobState::failed);
        } catch (const std::exception& e) {
            std::cerr << "job " << job->id << " (" << job->kind << ") failed: " << e.what() << "\n";
            {
                std::lock_guard l(job->mutex);
                job->error = "internal error";
                job->exception = std::current_exception();
            }
            finish(JobState::failed);
        }
    }
}

void Services::finish_job(Job& job, JobState state)
{
    bool save = false;
    storage::SavedJobEnd end;
    {
        std::lock_guard l(job.mutex);
        // A job stopped by the server stopping is not saved as cancelled: the next start reports
        // it failed, cut off by the restart, which is what happened to it.
        save = !job.end_saved && !(shutting_down_ && state != JobState::done);
        if (save) {
            end = {.id = job.id,
                   .state = std::string(job_state_name(state)),
                   .error = job.error,
                   .result = job.result.is_null() ? std::string() : job.result.dump(),
                   .result_type = job.result_content_type,
                   .result_name = job.result_file_name,
                   .expires_unix = unix_now() + static_cast<std::int64_t>(config_.export_ttl.count())};
            end.result_file = std::exchange(job.result_path, {});
        }
    }
    if (save) {
        try {
            note_usage(job.owner, sessions_->finish_job(end));
        } catch (const std::exception& e) {
            std::cerr << "job " << job.id << ": its end could not be saved: " << e.what() << "\n";
            std::error_code ec;
            if (!end.result_file.empty()) std::filesystem::remove(end.result_file, ec);
            std::lock_guard l(job.mutex);
            state = JobState::failed;
            job.error = std::string("its result could not be saved: ") + e.what();
            job.result = nullptr;
        }
    }
    {
        std::lock_guard l(job.mutex);
        job.state = state;
        if (state == JobState::done) job.progress = 1.0;
        ++job.version;
    }
    job.changed.notify_all();
}

std::shared_ptr<Job> Services::job(const Principal& p, const std::string& id)
{
    std::shared_ptr<Job> found;
    {
        std::lock_guard lock(jobs_mutex_);
        if (const auto it = jobs_.find(id); it != jobs_.end()) found = it->second;
    }
    if (!found) {
        // A job of an earlier start forgotten from memory, or another replica's.
        const std::optional<storage::SavedJob> saved = id.size() <= 64 ? sessions_->load_job(id, cut_off_reason) : std::nullopt;
        if (!saved) throw NotFoundError("no job '" + id.substr(0, 64) + "'");
        found = job_from_saved(*saved);
    }
    if (found->owner != p.name && !p.admin) throw ForbiddenError("job '" + id + "' belongs to another user");
    return found;
}

Services::JobResult Services::job_result(const Principal& p, const std::string& id)
{
    const std::shared_ptr<Job> j = job(p, id);
    if (j->state != JobState::done)
        throw ConflictError("job '" + j->id + "' is " + std::string(job_state_name(j->state)) + ", not done");
    JobResult out;
    {
        std::lock_guard lock(j->mutex);
        out.content_type = j->result_content_type;
        out.file_name = j->result_file_name;
    }
    if (out.content_type.empty()) throw NotFoundError("job '" + j->id + "' has no file result (see its JSON result)");
    expire_results();
    try {
        out.file = sessions_->job_result(j->id);
    } catch (const NotFoundError&) {
        throw NotFoundError("the result of job '" + j->id + "' expired: results are kept " +
                            std::to_string(config_.export_ttl.count()) + " s after the job ends (--export-ttl)");
    }
    return out;
}

void Services::cancel_job(const Principal& p, const std::string& id)
{
    const std::shared_ptr<Job> j = job(p, id);
    j->cancel = true;
    {
        std::lock_guard lock(j->mutex);
        ++j->version;
    }
    j->changed.notify_all();
}

} // namespace stsculpt::server
