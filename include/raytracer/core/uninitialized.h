// Storage for N objects that is left as it is: each element is constructed
// (or assigned, for trivial types) only where it is used. The batched ray
// paths fill only their active lanes; zeroing whole arrays of rays, colours
// and contexts first was a tenth of a Phong sample's instructions
// (callgrind).
#pragma once

#include <cstddef>
#include <new>
#include <type_traits>

namespace rt {

template <typename T, size_t N>
class UninitializedArray {
public:
    static_assert(std::is_trivially_destructible<T>::value, "elements are never destroyed");
    T *data() { return std::launder(reinterpret_cast<T *>(storage_)); }
    const T *data() const { return std::launder(reinterpret_cast<const T *>(storage_)); }
    T &operator[](size_t i) { return data()[i]; }
    const T &operator[](size_t i) const { return data()[i]; }

private:
    alignas(T) unsigned char storage_[N * sizeof(T)];
};

}  // namespace rt
