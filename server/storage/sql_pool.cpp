#include "storage/sql_connection.h"

#include <algorithm>

#include "stsculpt/error.h"

namespace stsculpt::server::storage {

SqlPool::SqlPool(SqlConnector connector, std::size_t max_connections)
    : connector_(std::move(connector)), max_connections_(std::max<std::size_t>(1, max_connections)) {
    Lease first = acquire();
}

SqlPool::Lease SqlPool::acquire() {
    std::unique_lock lock(mutex_);
    ready_.wait(lock, [&] { return !idle_.empty() || open_ < max_connections_; });
    if (!idle_.empty()) {
        auto connection = std::move(idle_.back());
        idle_.pop_back();
        return Lease(*this, std::move(connection));
    }
    ++open_;
    lock.unlock();
    try {
        return Lease(*this, connector_());
    } catch (...) {
        lock.lock();
        --open_;
        ready_.notify_one();
        throw;
    }
}

void SqlPool::release(std::unique_ptr<SqlConnection> connection) {
    const bool reusable = connection->healthy();
    if (!reusable) connection.reset();  // closed outside the pool lock
    std::lock_guard lock(mutex_);
    if (reusable) {
        idle_.push_back(std::move(connection));
    } else {
        --open_;
    }
    ready_.notify_one();
}

std::int64_t sql_integer(const std::string& text, const char* what) {
    try {
        std::size_t used = 0;
        const long long v = std::stoll(text, &used);
        if (used != text.size()) throw std::invalid_argument(text);
        return v;
    } catch (const std::exception&) {
        throw Error(std::string("database holds a non-integer as ") + what + ": '" + text.substr(0, 64) + "'");
    }
}

} // namespace stsculpt::server::storage
