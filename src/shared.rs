//! [`SharedMut`]: a slice that the iterations of a parallel loop write at disjoint indices,
//! for the passes whose outputs are not one chunk per task (walls write only wall entries,
//! the pair pass writes both particles of a pair).

/// A slice that parallel iterations write at disjoint indices (each index by at most one
/// iteration, and never read by another while it may be written).
#[derive(Clone, Copy)]
pub(crate) struct SharedMut<T> {
    ptr: *mut T,
    len: usize,
}
unsafe impl<T: Send> Send for SharedMut<T> {}
unsafe impl<T: Send> Sync for SharedMut<T> {}
impl<T: Copy> SharedMut<T> {
    pub(crate) fn new(v: &mut [T]) -> Self {
        Self { ptr: v.as_mut_ptr(), len: v.len() }
    }
    /// # Safety
    /// No other iteration writes index `i` during the loop.
    #[inline(always)]
    pub(crate) unsafe fn read(&self, i: usize) -> T {
        assert!(i < self.len);
        unsafe { self.ptr.add(i).read() }
    }
    /// # Safety
    /// Index `i` is written by this iteration only and read by no other.
    #[inline(always)]
    pub(crate) unsafe fn write(&self, i: usize, v: T) {
        assert!(i < self.len);
        unsafe { self.ptr.add(i).write(v) }
    }
}
