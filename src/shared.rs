//! [`SharedMut`]: a slice that the iterations of a parallel loop write at disjoint indices,
//! for the passes whose outputs are not one chunk per task (walls write only wall entries,
//! the pair pass writes both particles of a pair).

use std::marker::PhantomData;

/// A slice that parallel iterations write at disjoint indices (each index by at most one
/// iteration, and never read by another while it may be written). It holds the slice's
/// mutable borrow for `'a`, so the slice can be neither used elsewhere nor moved or dropped
/// while a `SharedMut` of it lives.
#[derive(Clone, Copy)]
pub(crate) struct SharedMut<'a, T> {
    ptr: *mut T,
    len: usize,
    slice: PhantomData<&'a mut [T]>,
}
unsafe impl<T: Send> Send for SharedMut<'_, T> {}
unsafe impl<T: Send> Sync for SharedMut<'_, T> {}
impl<'a, T: Copy> SharedMut<'a, T> {
    pub(crate) fn new(v: &'a mut [T]) -> Self {
        Self { ptr: v.as_mut_ptr(), len: v.len(), slice: PhantomData }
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
