//! Running many simulations in parallel, one worker (its own simulation, policy, ...) per thread.

/// Runs `work(&mut worker, k)` for every `k` in `0..count` on `threads` threads, each thread
/// building its worker once with `init`; thread `t` takes `k = t, t + threads, ...`, so which
/// thread runs an item never changes its result when `work` is a function of `k`. Results come
/// back in `k` order; the first error (or `panicked()` for a thread that panicked) is returned.
///
/// # Errors
/// The first error of `init` or `work`.
pub fn map_indices<W, T, E>(
    count: usize,
    threads: usize,
    init: impl Fn() -> Result<W, E> + Sync,
    work: impl Fn(&mut W, usize) -> Result<T, E> + Sync,
    panicked: impl Fn() -> E,
) -> Result<Vec<T>, E>
where
    T: Send,
    E: Send,
{
    let threads = threads.clamp(1, count.max(1));
    let parts: Vec<Result<Vec<(usize, T)>, E>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let (init, work) = (&init, &work);
                scope.spawn(move || {
                    let mut worker = init()?;
                    (t..count)
                        .step_by(threads)
                        .map(|k| Ok((k, work(&mut worker, k)?)))
                        .collect()
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|_| Err(panicked())))
            .collect()
    });
    let mut all = Vec::with_capacity(count);
    for part in parts {
        all.extend(part?);
    }
    all.sort_by_key(|(k, _)| *k);
    Ok(all.into_iter().map(|(_, v)| v).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_come_back_in_order_whatever_the_thread_count() {
        for threads in [1, 2, 5] {
            let out: Result<Vec<usize>, String> =
                map_indices(7, threads, || Ok(10), |w, k| Ok(*w + k), || "panic".into());
            assert_eq!(out, Ok((10..17).collect::<Vec<_>>()));
        }
        let failed: Result<Vec<usize>, String> = map_indices(
            3,
            2,
            || Ok(()),
            |_, k| if k == 1 { Err("bad".into()) } else { Ok(k) },
            || "panic".into(),
        );
        assert_eq!(failed, Err("bad".to_string()));
    }
}
