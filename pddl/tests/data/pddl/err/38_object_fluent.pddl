; expect: 4:28 unsupported: object fluents (function type other than `number`)
(define (domain trucks)
  (:types location)
  (:functions (position) - location))
